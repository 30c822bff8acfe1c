"""Print the requirements pyproject.toml declares, for pip: ``build`` or ``runtime``.

``runtime`` is the project's dependencies plus the ``dev`` extra: everything ``make setup``
installs before it builds rotor-sim itself.
"""

import sys
import tomllib

with open("pyproject.toml", "rb") as stream:
    config = tomllib.load(stream)
which = sys.argv[1] if len(sys.argv) > 1 else "runtime"
if which == "build":
    names = config["build-system"]["requires"]
elif which == "runtime":
    project = config["project"]
    names = project["dependencies"] + project["optional-dependencies"]["dev"]
else:
    raise SystemExit(f"usage: {sys.argv[0]} build|runtime")
print("\n".join(names))
