"""Model parameters: frozen, validated dataclasses in SI units, loaded from TOML presets.

A preset describes one blade-absorber configuration of the paper (Table 1, Table 3, Fig. 17):
the blade as spanwise segments of constant section properties, the hinges, the absorber, the
rotor, the structural damping and the discretisation. Every field is in SI units (angles in
rad) except where its name ends in ``_deg`` or ``_rpm`` (TOML edges only).

Presets ship in ``solver/presets/NAME.toml``; :func:`load_preset` accepts a name or a path.
Bad values raise :class:`ParameterError` naming the field.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from solver.validation import (
    ParameterError,
    check_non_negative,
    check_positive,
    check_real,
    require,
)

PRESET_DIR = Path(__file__).resolve().parent / "presets"

HingeMode = Literal["locked", "free", "sprung"]
InflowModel = Literal["pitt-peters", "uniform"]
INFLOW_MODELS: tuple[str, ...] = ("pitt-peters", "uniform")
"""The induced-inflow models of ``[aerodynamics] inflow`` (`solver.aero.coupling`)."""


@dataclass(frozen=True)
class BladeSegment:
    """A spanwise stretch of the blade with constant section properties.

    Span coordinate ``x`` (m) is measured from the pitch hinge (the beam root).
    """

    x_start_m: float
    x_end_m: float
    mass_kg_m: float
    """Mass per unit length m (kg/m)."""
    ea_n: float
    """Axial stiffness EA (N)."""
    ei_flap_nm2: float
    """Flapwise bending stiffness EI (N m^2), bending in w."""
    ei_lag_nm2: float
    """Lagwise bending stiffness EI (N m^2), bending in v."""
    gj_nm2: float
    """Torsional stiffness GJ (N m^2)."""
    i_flap_kg_m: float
    """Flapwise cross-sectional mass moment of inertia per length, int rho zeta^2 dA (kg m)."""
    i_lag_kg_m: float
    """Lagwise cross-sectional mass moment of inertia per length, int rho eta^2 dA (kg m)."""
    cg_offset_m: float = 0.0
    """Centre of gravity ahead of the elastic axis, toward the leading edge (m)."""
    ea_ka2_nm2: float = 0.0
    """Trapeze stiffness EA k_A^2 (N m^2); 0 neglects it."""
    pretwist_rad: float = 0.0
    """Pretwist theta_t of the segment (rad), constant along it."""

    def __post_init__(self) -> None:
        check_non_negative(self.x_start_m, "x_start_m")
        check_positive(self.x_end_m - self.x_start_m, "x_end_m - x_start_m")
        for name in ("mass_kg_m", "ea_n", "ei_flap_nm2", "ei_lag_nm2", "gj_nm2"):
            check_positive(getattr(self, name), name)
        for name in ("i_flap_kg_m", "i_lag_kg_m", "ea_ka2_nm2"):
            check_non_negative(getattr(self, name), name)
        check_real(self.cg_offset_m, "cg_offset_m")
        check_real(self.pretwist_rad, "pretwist_rad")


@dataclass(frozen=True)
class Hinge:
    """A rigid hinge: locked (a clamp), free, or sprung with a rotational spring and damper."""

    mode: HingeMode = "locked"
    stiffness_nm_rad: float = 0.0
    """Rotational spring (N m/rad), used when ``mode == "sprung"``."""
    damping_nms_rad: float = 0.0
    """Rotational viscous damper (N m s/rad), used when ``mode`` is free or sprung."""

    def __post_init__(self) -> None:
        require(
            self.mode in ("locked", "free", "sprung"),
            "mode",
            f"must be 'locked', 'free' or 'sprung', got {self.mode!r}",
        )
        check_non_negative(self.stiffness_nm_rad, "stiffness_nm_rad")
        check_non_negative(self.damping_nms_rad, "damping_nms_rad")
        if self.mode == "sprung":
            check_positive(self.stiffness_nm_rad, "stiffness_nm_rad")

    @property
    def is_dof(self) -> bool:
        """True when the hinge angle is a generalized coordinate."""
        return self.mode != "locked"


@dataclass(frozen=True)
class Hinges:
    """Hinge sequence hub -> flap -> lag -> pitch -> beam (Eq. 5, Fig. 4)."""

    d_of_m: float = 0.0
    """Hub centre to flap hinge (m)."""
    d_fl_m: float = 0.0
    """Flap hinge to lag hinge (m)."""
    d_lp_m: float = 0.0
    """Lag hinge to pitch hinge (the beam root) (m)."""
    precone_rad: float = 0.0
    """Precone beta_0 (rad), up positive."""
    flap: Hinge = field(default_factory=Hinge)
    lag: Hinge = field(default_factory=Hinge)
    pitch: Hinge = field(default_factory=Hinge)

    def __post_init__(self) -> None:
        for name in ("d_of_m", "d_fl_m", "d_lp_m"):
            check_non_negative(getattr(self, name), name)
        check_real(self.precone_rad, "precone_rad")

    @property
    def root_offset_m(self) -> float:
        """Hub centre to beam root along the undeformed blade (m)."""
        return self.d_of_m + self.d_fl_m + self.d_lp_m


STOP_STIFFNESS_N_M1_5 = 2.0e7
"""Default contact stiffness of the absorber's end stops (N/m^1.5): a 6 kg absorber pressed
on its stop by its centrifugal force at 300 rpm and 0.1 m, ``m_a Omega^2 eta`` = 592 N,
penetrates ``(592 / k_c)^(2/3)`` = 0.96 mm (1 % of a 0.1 m stroke limit; at the default
0.4 m of the Sec. IV presets, 2368 N, 2.4 mm, 0.6 %); the contact's
tangent stiffness there, ``3/2 k_c d^(1/2)`` = 9.3e5 N/m, makes a 63 Hz oscillation of the
mass on the stop, 29 steps of 1 deg at 300 rpm per period (docs/aeroelastic-rotor.md)."""
STOP_DAMPING_S_M = 0.2
"""Default Hunt-Crossley damping of the end stops (s/m): restitution about 0.8 at 1 m/s."""


@dataclass(frozen=True)
class Absorber:
    """The 1-DOF chordwise absorber (Sec. II-D, Eq. 14)."""

    mass_kg: float
    natural_frequency_hz: float
    """Nonrotating natural frequency f_a (Hz): k_a = m_a (2 pi f_a)^2."""
    damping_ratio: float
    """zeta_a (-): c_a = 2 zeta_a sqrt(k_a m_a)."""
    station_m: float
    """Span station x_a from the pitch hinge (m)."""
    initial_offset_m: float = 0.0
    """Initial chordwise position y_a0 from the pitch axis, toward the leading edge (m)."""
    stroke_limit_m: float | None = None
    """Half-width of the cavity the mass moves in, about y_a0 (m): its end stops are at
    ``y_a = +/- stroke_limit_m`` (`solver.terms.end_stops`). None: the chord
    (`BladeModel.absorber_stroke_limit_m`)."""
    stop_stiffness_n_m1_5: float = STOP_STIFFNESS_N_M1_5
    """Contact stiffness k_c of the end stops (N/m^1.5): ``F = k_c d^(3/2) (1 + 3/2 alpha
    d_dot)``, d the penetration beyond a stop (m)."""
    stop_damping_s_m: float = STOP_DAMPING_S_M
    """Hunt-Crossley damping alpha of the end stops (s/m): the coefficient of restitution of
    an impact at speed v is about ``1 - alpha v``; 0 for an elastic stop."""

    def __post_init__(self) -> None:
        check_positive(self.mass_kg, "mass_kg")
        check_positive(self.natural_frequency_hz, "natural_frequency_hz")
        check_non_negative(self.damping_ratio, "damping_ratio")
        check_non_negative(self.station_m, "station_m")
        check_real(self.initial_offset_m, "initial_offset_m")
        if self.stroke_limit_m is not None:
            check_positive(self.stroke_limit_m, "stroke_limit_m")
        check_positive(self.stop_stiffness_n_m1_5, "stop_stiffness_n_m1_5")
        check_non_negative(self.stop_damping_s_m, "stop_damping_s_m")

    @property
    def stiffness_n_m(self) -> float:
        """Spring stiffness k_a (N/m)."""
        return self.mass_kg * (2.0 * math.pi * self.natural_frequency_hz) ** 2

    @property
    def damping_ns_m(self) -> float:
        """Damper c_a (N s/m)."""
        return 2.0 * self.damping_ratio * math.sqrt(self.stiffness_n_m * self.mass_kg)


@dataclass(frozen=True)
class PointMass:
    """A concentrated mass fixed to a blade section (a tip or balance mass), no rotary inertia.

    It sits at span station ``station_m`` on the section's chordwise axis, ``eta_m`` ahead of the
    elastic axis (toward the leading edge), ``zeta_s = 0``; it moves with the section (Eq. 5).
    """

    mass_kg: float
    station_m: float
    """Span station x from the pitch hinge (m)."""
    eta_m: float = 0.0
    """Chordwise offset from the elastic axis, toward the leading edge (m)."""

    def __post_init__(self) -> None:
        check_positive(self.mass_kg, "mass_kg")
        check_non_negative(self.station_m, "station_m")
        check_real(self.eta_m, "eta_m")


@dataclass(frozen=True)
class StructuralDamping:
    """Modal structural damping on chosen modes of the nonrotating blade (Sec. III, IV-B)."""

    modes: tuple[str, ...] = ()
    """Mode labels of the nonrotating blade without absorber, e.g. ("1L", "2L")."""
    ratio: float = 0.0
    """Damping ratio of each of those modes (-)."""

    def __post_init__(self) -> None:
        require(
            isinstance(self.modes, tuple) and all(isinstance(m, str) for m in self.modes),
            "modes",
            "must be a list of mode labels such as '1L'",
        )
        check_non_negative(self.ratio, "ratio")
        require(self.ratio < 1.0, "ratio", f"must be < 1, got {self.ratio}")


@dataclass(frozen=True)
class Rotor:
    """Rotor data (Table 3)."""

    radius_m: float
    rotor_speed_rad_s: float = 0.0
    """Omega (rad/s); 0 for the nonrotating blade."""
    n_blades: int = 4
    chord_m: float = 0.4

    def __post_init__(self) -> None:
        check_positive(self.radius_m, "radius_m")
        check_non_negative(self.rotor_speed_rad_s, "rotor_speed_rad_s")
        require(
            isinstance(self.n_blades, int) and self.n_blades >= 1,
            "n_blades",
            f"must be an integer >= 1, got {self.n_blades!r}",
        )
        check_positive(self.chord_m, "chord_m")


@dataclass(frozen=True)
class Flight:
    """The flight state and wind-tunnel trim targets a preset is flown at (TOML ``[flight]``,
    angles also as ``_deg``): the defaults of ``rotor-sim trim`` and of the node.

    The defaults are the paper's baseline (Sec. IV-A: mu = 0.15, C_T = 0.006, beta_1c =
    beta_1s = 0) and two values the paper does not state, chosen here: the shaft angle,
    -1 deg (tilted forward: the propulsive force of a fuselage with f / A = 0.01 at mu = 0.15
    and C_T = 0.006 needs ``alpha = -0.5 mu^2 (f / A) / C_T = -1.1 deg``), and sea-level ISA
    air, 1.225 kg/m^3.
    """

    advance_ratio: float = 0.15
    """mu = V cos(alpha_s) / (Omega R) (-)."""
    thrust_coefficient: float = 0.006
    """C_T target, T / (rho pi R^2 (Omega R)^2) (-)."""
    beta_1c_rad: float = 0.0
    """Longitudinal tip-path-plane tilt target (rad), the cos(psi) flap."""
    beta_1s_rad: float = 0.0
    """Lateral tip-path-plane tilt target (rad), the sin(psi) flap."""
    shaft_angle_rad: float = math.radians(-1.0)
    """alpha_s, positive aft (rad)."""
    air_density_kg_m3: float = 1.225
    """rho (kg/m^3)."""

    def __post_init__(self) -> None:
        check_real(self.advance_ratio, "advance_ratio", minimum=0.0, maximum=1.0)
        check_real(self.thrust_coefficient, "thrust_coefficient", minimum=0.0, maximum=0.05)
        for name in ("beta_1c_rad", "beta_1s_rad"):
            check_real(getattr(self, name), name, minimum=-0.2, maximum=0.2)
        check_real(
            self.shaft_angle_rad, "shaft_angle_rad", minimum=-math.pi / 2, maximum=math.pi / 2
        )
        check_real(self.air_density_kg_m3, "air_density_kg_m3", minimum=1e-3, maximum=2.0)


@dataclass(frozen=True)
class TrimLimits:
    """The envelope the wind-tunnel trim keeps the controls in (TOML ``[trim]``, angles also as
    ``_deg``): a target it cannot meet inside is out of reach, and the trim stops there
    (`solver.flight.trim_rotor`) instead of driving the rotor into a state no blade flies.

    Defaults (the paper states none): collective -5 to 20 deg, each cyclic within +-12 deg:
    beyond 20 deg the NACA 0012 blade is stalled over most of the disk (the baseline trims at
    5.8 deg), and 12 deg of cyclic is twice what the paper's trim states (tip-path-plane tilts
    up to 2 deg at mu 0.25) ask."""

    collective_min_rad: float = math.radians(-5.0)
    """Lowest theta_0 (rad)."""
    collective_max_rad: float = math.radians(20.0)
    """Highest theta_0 (rad)."""
    cyclic_max_rad: float = math.radians(12.0)
    """Largest |theta_1c| and |theta_1s| (rad)."""

    def __post_init__(self) -> None:
        check_real(self.collective_min_rad, "trim.collective_min_rad", minimum=-0.5, maximum=0.5)
        check_real(self.collective_max_rad, "trim.collective_max_rad", minimum=-0.5, maximum=0.5)
        if not self.collective_min_rad < self.collective_max_rad:
            raise ParameterError(
                "trim: collective_min must be below collective_max, got "
                f"{math.degrees(self.collective_min_rad):g} and "
                f"{math.degrees(self.collective_max_rad):g} deg"
            )
        check_real(self.cyclic_max_rad, "trim.cyclic_max_rad", minimum=0.0, maximum=0.35)

    def bounds(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """``(low, high)`` of ``(theta_0, theta_1c, theta_1s)`` (rad)."""
        c = self.cyclic_max_rad
        return (self.collective_min_rad, -c, -c), (self.collective_max_rad, c, c)


@dataclass(frozen=True)
class BladeModel:
    """Everything the structural model needs, validated as a whole."""

    name: str
    segments: tuple[BladeSegment, ...]
    rotor: Rotor
    hinges: Hinges = field(default_factory=Hinges)
    absorber: Absorber | None = None
    point_masses: tuple[PointMass, ...] = ()
    """Concentrated masses fixed to the blade (TOML ``[[point_masses]]``)."""
    damping: StructuralDamping = field(default_factory=StructuralDamping)
    n_elements: int = 10
    description: str = ""
    airfoil: str = "naca0012"
    """The section's C81 table: a shipped name (`solver.aero.airfoil`) or a file path (TOML
    ``[aerodynamics] airfoil``, relative to the preset file)."""
    aerodynamics_enabled: bool = False
    """Whether the aerodynamic force term (`solver.terms.aerodynamics`, Eq. 11-13) acts on the
    blade (TOML ``[aerodynamics] enabled``); off by default: the blade in vacuum."""
    aerodynamic_center_offset_m: float = 0.0
    """Chordwise offset of the aerodynamic centre (the quarter chord) ahead of the pitch axis
    (m, toward the leading edge; TOML ``[aerodynamics] ac_offset_m``); 0: the pitch axis at
    the quarter chord."""
    flight: Flight = field(default_factory=Flight)
    """The flight state and trim targets it is flown at (TOML ``[flight]``, `Flight`)."""
    trim: TrimLimits = field(default_factory=TrimLimits)
    """The controls' envelope of the trim (TOML ``[trim]``, `TrimLimits`)."""
    aerodynamic_root_cutout_m: float = 0.0
    """Radius from the hub centre inside which the blade carries no air loads (m; TOML
    ``[aerodynamics] root_cutout_m``); 0: aerodynamic from the root of the beam."""
    inflow_model: InflowModel = "pitt-peters"
    """The induced inflow (TOML ``[aerodynamics] inflow``, `solver.aero.coupling`):
    ``"pitt-peters"``, the three dynamic states (the default), or ``"uniform"``, the momentum
    (Glauert) value of the rotor's C_T over the last revolution, no harmonics."""

    def __post_init__(self) -> None:
        require(len(self.segments) > 0, "segments", "at least one blade segment is needed")
        require(
            isinstance(self.n_elements, int) and 1 <= self.n_elements <= 200,
            "n_elements",
            f"must be an integer in [1, 200], got {self.n_elements!r}",
        )
        require(
            abs(self.segments[0].x_start_m) < 1e-12,
            "segments[0].x_start_m",
            "the blade must start at the pitch hinge (0 m)",
        )
        for i in range(1, len(self.segments)):
            require(
                abs(self.segments[i].x_start_m - self.segments[i - 1].x_end_m) < 1e-9,
                f"segments[{i}].x_start_m",
                "segments must be contiguous and ordered by span",
            )
        reach = self.hinges.root_offset_m + self.length_m
        require(
            abs(reach - self.rotor.radius_m) <= 1e-6 * self.rotor.radius_m,
            "rotor.radius_m",
            f"hinge offsets + blade length = {reach:.6g} m must equal the radius "
            f"{self.rotor.radius_m:.6g} m",
        )
        if self.absorber is not None:
            require(
                self.absorber.station_m <= self.length_m + 1e-12,
                "absorber.station_m",
                f"{self.absorber.station_m} m is beyond the blade tip at {self.length_m} m",
            )
        require(
            isinstance(self.point_masses, tuple)
            and all(isinstance(p, PointMass) for p in self.point_masses),
            "point_masses",
            "must be a tuple of PointMass",
        )
        require(
            isinstance(self.aerodynamics_enabled, bool),
            "aerodynamics.enabled",
            f"must be true or false, got {self.aerodynamics_enabled!r}",
        )
        require(
            self.inflow_model in INFLOW_MODELS,
            "aerodynamics.inflow",
            f"must be one of {', '.join(repr(m) for m in INFLOW_MODELS)}, "
            f"got {self.inflow_model!r}",
        )
        check_real(self.aerodynamic_center_offset_m, "aerodynamics.ac_offset_m")
        check_non_negative(self.aerodynamic_root_cutout_m, "aerodynamics.root_cutout_m")
        require(
            self.aerodynamic_root_cutout_m < self.rotor.radius_m,
            "aerodynamics.root_cutout_m",
            f"{self.aerodynamic_root_cutout_m} m is not inside the radius {self.rotor.radius_m} m",
        )
        for i, pm in enumerate(self.point_masses):
            require(
                pm.station_m <= self.length_m + 1e-12,
                f"point_masses[{i}].station_m",
                f"{pm.station_m} m is beyond the blade tip at {self.length_m} m",
            )

    @property
    def length_m(self) -> float:
        """Beam length from the pitch hinge to the tip (m)."""
        return self.segments[-1].x_end_m

    @property
    def absorber_stroke_limit_m(self) -> float:
        """Half-width of the absorber's cavity about y_a0 (m): ``absorber.stroke_limit_m``, or
        by default the chord (0.4 m for the Sec. IV presets): it keeps a runaway absorber
        within a chord of its place, and lies beyond every motion of the paper's absorbers
        (the Sec. III shaker test moves the 6 kg tip absorber 33 cm peak to peak, 16 cm
        either way; the Sec. IV free periodic strokes reach 12.5 cm), which therefore never
        meet it. A cavity inside the section is a choice of geometry to be given: 0.1 m, the
        leading edge's distance ahead of the pitch axis of the Sec. IV blades, would stop the
        1/rev absorber from 6.8 Hz (docs/aeroelastic-rotor.md). NaN without absorber."""
        a = self.absorber
        if a is None:
            return math.nan
        if a.stroke_limit_m is not None:
            return a.stroke_limit_m
        return self.rotor.chord_m

    @property
    def blade_mass_kg(self) -> float:
        """Mass of the blade structure, without the absorber (kg)."""
        return sum(s.mass_kg_m * (s.x_end_m - s.x_start_m) for s in self.segments)

    def segment_at(self, x_m: float) -> BladeSegment:
        """The segment holding span station ``x_m`` (the outer one at a boundary)."""
        for segment in reversed(self.segments):
            if x_m >= segment.x_start_m - 1e-12:
                return segment
        return self.segments[0]

    def with_changes(self, **changes: Any) -> BladeModel:
        """A copy with some fields replaced (validated again)."""
        return dataclasses.replace(self, **changes)

    def with_rotor_speed(self, rotor_speed_rad_s: float) -> BladeModel:
        """A copy spinning at ``rotor_speed_rad_s`` (rad/s, finite, >= 0), all else equal."""
        rotor = dataclasses.replace(self.rotor, rotor_speed_rad_s=float(rotor_speed_rad_s))
        return dataclasses.replace(self, rotor=rotor)


# ------------------------------------------------------------------------------ TOML loading
def available_presets() -> list[str]:
    """Names of the presets shipped in ``solver/presets``."""
    return sorted(p.stem for p in PRESET_DIR.glob("*.toml"))


def preset_path(name_or_path: str | Path) -> Path:
    """Resolve a preset name (``uniform-blade``) or a path to a TOML file."""
    candidate = Path(name_or_path)
    if candidate.suffix == ".toml" or candidate.exists():
        if not candidate.is_file():
            raise ParameterError(f"preset file {candidate} does not exist")
        return candidate
    path = PRESET_DIR / f"{name_or_path}.toml"
    if not path.is_file():
        raise ParameterError(
            f"unknown preset {str(name_or_path)!r}; available: {', '.join(available_presets())}"
        )
    return path


def load_preset(name_or_path: str | Path) -> BladeModel:
    """Load a preset by name or path and validate it.

    Raises
    ------
    ParameterError
        On a missing, unknown or out-of-range field; the message names it.
    """
    path = preset_path(name_or_path)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise ParameterError(f"{path}: not valid TOML: {error}") from None
    try:
        return model_from_dict(data, default_name=path.stem, base_dir=path.parent)
    except ParameterError as error:
        raise ParameterError(f"{path.name}: {error}") from None


def _build(cls: type, data: Mapping[str, Any], where: str, **extra: Any) -> Any:
    if not isinstance(data, Mapping):
        raise ParameterError(f"{where}: must be a table, got {data!r}")
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ParameterError(f"{where}: unknown field(s) {unknown}; known: {sorted(names)}")
    kwargs = {**data, **extra}
    missing = [
        f.name
        for f in dataclasses.fields(cls)
        if f.name not in kwargs
        and f.default is dataclasses.MISSING
        and f.default_factory is dataclasses.MISSING
    ]
    if missing:
        raise ParameterError(f"{where}: missing field(s) {missing}")
    try:
        return cls(**kwargs)
    except ParameterError as error:
        raise ParameterError(f"{where}.{error}") from None
    except TypeError as error:
        raise ParameterError(f"{where}: {error}") from None


def _degrees_to_radians(table: dict[str, Any], where: str) -> dict[str, Any]:
    out = dict(table)
    for key in list(out):
        if key.endswith("_deg"):
            check_real(out[key], f"{where}.{key}")
            rad_key = key[: -len("_deg")] + "_rad"
            if rad_key in out:
                raise ParameterError(f"{where}: give {key} or {rad_key}, not both")
            out[rad_key] = math.radians(out.pop(key))
    return out


def model_from_dict(
    data: Mapping[str, Any], default_name: str = "custom", base_dir: Path | None = None
) -> BladeModel:
    """Build a :class:`BladeModel` from the TOML layout of the presets (see presets/*.toml)."""
    known = {
        "name",
        "description",
        "rotor",
        "blade",
        "hinges",
        "absorber",
        "point_masses",
        "damping",
        "mesh",
        "aerodynamics",
        "flight",
        "trim",
    }
    unknown = sorted(set(data) - known)
    if unknown:
        raise ParameterError(f"unknown top-level table(s) {unknown}; known: {sorted(known)}")
    rotor_table = dict(data.get("rotor", {}))
    if "rotor_speed_rpm" in rotor_table:
        if "rotor_speed_rad_s" in rotor_table:
            raise ParameterError("rotor: give rotor_speed_rpm or rotor_speed_rad_s, not both")
        rpm = rotor_table.pop("rotor_speed_rpm")
        check_real(rpm, "rotor.rotor_speed_rpm")
        rotor_table["rotor_speed_rad_s"] = rpm * 2.0 * math.pi / 60.0
    rotor = _build(Rotor, rotor_table, "rotor")

    blade = data.get("blade", {})
    segment_tables = blade.get("segments", [])
    if not isinstance(segment_tables, list) or not segment_tables:
        raise ParameterError("blade.segments: at least one [[blade.segments]] table is needed")
    segments = tuple(
        _build(BladeSegment, _degrees_to_radians(s, f"blade.segments[{i}]"), f"blade.segments[{i}]")
        for i, s in enumerate(segment_tables)
    )

    hinge_table = _degrees_to_radians(dict(data.get("hinges", {})), "hinges")
    hinge_parts = {
        key: _build(Hinge, hinge_table.pop(key), f"hinges.{key}")
        for key in ("flap", "lag", "pitch")
        if key in hinge_table
    }
    hinges = _build(Hinges, hinge_table, "hinges", **hinge_parts)

    absorber = None
    if "absorber" in data:
        absorber = _build(Absorber, data["absorber"], "absorber")

    point_tables = data.get("point_masses", [])
    if not isinstance(point_tables, list):
        raise ParameterError("point_masses: must be an array of tables [[point_masses]]")
    point_masses = tuple(
        _build(PointMass, t, f"point_masses[{i}]") for i, t in enumerate(point_tables)
    )

    damping_table = dict(data.get("damping", {}))
    if "modes" in damping_table:
        damping_table["modes"] = tuple(damping_table["modes"])
    damping = _build(StructuralDamping, damping_table, "damping")

    mesh = dict(data.get("mesh", {}))
    unknown_mesh = sorted(set(mesh) - {"n_elements"})
    if unknown_mesh:
        raise ParameterError(f"mesh: unknown field(s) {unknown_mesh}; known: ['n_elements']")
    flight_table = _degrees_to_radians(dict(data.get("flight", {})), "flight")
    trim_table = _degrees_to_radians(dict(data.get("trim", {})), "trim")
    return BladeModel(
        name=str(data.get("name", default_name)),
        description=str(data.get("description", "")),
        segments=segments,
        rotor=rotor,
        hinges=hinges,
        absorber=absorber,
        point_masses=point_masses,
        damping=damping,
        n_elements=mesh.get("n_elements", 10),
        flight=_build(Flight, flight_table, "flight"),
        trim=_build(TrimLimits, trim_table, "trim"),
        **_aerodynamics_of(data.get("aerodynamics", {}), base_dir),
    )


_AERO_FIELDS = {
    "airfoil": "airfoil",
    "enabled": "aerodynamics_enabled",
    "ac_offset_m": "aerodynamic_center_offset_m",
    "root_cutout_m": "aerodynamic_root_cutout_m",
    "inflow": "inflow_model",
}
"""The ``[aerodynamics]`` keys and the `BladeModel` fields they set."""


def _aerodynamics_of(table: Any, base_dir: Path | None) -> dict[str, Any]:
    """The `BladeModel` fields of the ``[aerodynamics]`` table (`_AERO_FIELDS`)."""
    if not isinstance(table, Mapping):
        raise ParameterError(f"aerodynamics: must be a table, got {table!r}")
    unknown = sorted(set(table) - set(_AERO_FIELDS))
    if unknown:
        raise ParameterError(
            f"aerodynamics: unknown field(s) {unknown}; known: {sorted(_AERO_FIELDS)}"
        )
    out: dict[str, Any] = {"airfoil": _airfoil_of(table, base_dir)}
    for key, name in _AERO_FIELDS.items():
        if key != "airfoil" and key in table:
            out[name] = table[key]
    return out


def _airfoil_of(table: Any, base_dir: Path | None) -> str:
    """The ``[aerodynamics]`` table's airfoil: a shipped name, or a C81 path made absolute
    (relative to the preset file's folder), checked to read as a C81 table."""
    if not isinstance(table, Mapping):
        raise ParameterError(f"aerodynamics: must be a table, got {table!r}")
    name = table.get("airfoil", "naca0012")
    if not isinstance(name, str) or not name:
        raise ParameterError(f"aerodynamics.airfoil: must be a table name or a path, got {name!r}")
    from solver.aero.airfoil import airfoil_path, load_airfoil

    candidate = Path(name)
    if base_dir is not None and not candidate.is_absolute() and candidate.suffix.lower() == ".c81":
        candidate = base_dir / candidate
        name = str(candidate)
    try:
        load_airfoil(airfoil_path(name))
    except ValueError as error:  # C81FormatError and the table checks
        raise ParameterError(f"aerodynamics.airfoil: {error}") from None
    return name
