cmake_minimum_required(VERSION 3.16)
project(rotor_sim_msgs)

# Built by scikit-build-core inside `pip install` (see ../pyproject.toml) or by plain CMake.
# The ROS 2 Jazzy wheels lay their CMake packages out under the Python prefix (<prefix>/share):
# point ament at that prefix unless the caller already did.
if(NOT DEFINED ENV{AMENT_PREFIX_PATH})
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  execute_process(
    COMMAND "${Python3_EXECUTABLE}" -c "import sysconfig; print(sysconfig.get_paths()['data'])"
    OUTPUT_VARIABLE _ros_prefix OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
  set(ENV{AMENT_PREFIX_PATH} "${_ros_prefix}")
  list(APPEND CMAKE_PREFIX_PATH "${_ros_prefix}")
  message(STATUS "rotor_sim_msgs: AMENT_PREFIX_PATH=${_ros_prefix}")
endif()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(service_msgs REQUIRED)  # services (srv/) depend on it; found here to fix it below

# The wheels' exported *__rosidl_generator_py targets carry an include directory from the
# machine the wheels were built on (/opt/python/...), which CMake rejects as a non-existent
# path. Nothing here needs it: clear it.
foreach(_dep builtin_interfaces std_msgs service_msgs)
  if(TARGET ${_dep}::${_dep}__rosidl_generator_py)
    set_target_properties(${_dep}::${_dep}__rosidl_generator_py
      PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "")
  endif()
endforeach()

file(GLOB _msg_files RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" CONFIGURE_DEPENDS
  "${CMAKE_CURRENT_SOURCE_DIR}/msg/*.msg")
list(SORT _msg_files)
file(GLOB _srv_files RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" CONFIGURE_DEPENDS
  "${CMAKE_CURRENT_SOURCE_DIR}/srv/*.srv")
list(SORT _srv_files)

rosidl_generate_interfaces(${PROJECT_NAME}
  ${_msg_files}
  ${_srv_files}
  DEPENDENCIES builtin_interfaces std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
