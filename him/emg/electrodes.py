"""Bipolar surface electrodes and the volume conductor between them and the muscles.

Each channel of the ring is a bipolar (differential) pair: two electrode bars on the skin, aligned with
the muscle fibres (the forearm axis) and :data:`INTER_ELECTRODE_MM` apart, the standard detection
system of armbands and wireless sensors (Merletti & Farina (eds.) 2016, Surface Electromyography:
Physiology, Engineering and Applications, Wiley-IEEE; the Delsys Trigno sensor's differential bars are
10 mm apart; the eight pods of a Thalmic Myo armband on a 25 cm forearm are about 3 cm apart).

**Volume conduction.** A muscle's motor-unit action potentials travel along its fibres, so each muscle
acts as a source spread along the forearm axis at a fixed point of the cross-section. The monopolar
potential of a source element at distance ``r`` through the tissue is taken as

    φ(r) = exp(-r / λ) / r,

the 1/r of a point current source in a conductor times an exponential attenuation with a length
constant λ (:data:`LENGTH_CONSTANT_MM`). The exponential stands for what a homogeneous model leaves
out: the low-pass, fast fall-off of the propagating potential with depth (the Bessel-function decay
of the action potential's spatial harmonics) and the insulating fat and bone layers of the limb
(Roeleveld et al. 1997, J Electromyogr Kinesiol 7:221–232, and Acta Physiol Scand 160:175–183, on
the steep fall-off of surface motor-unit potentials with the source's distance; Lowery et al. 2002,
IEEE Trans Biomed Eng 49:446–454, and 2003, J Appl Physiol 94:1324–1334, multilayer finite-element
limb models of how distance, fat and bone shape the signal and its crosstalk). λ varies
between subjects (:attr:`him.emg.subject.SubjectModel.length_constant_mm`); 10 mm is the value at
which a 16-electrode ring read at every 2nd electrode and 200 Hz shows the inter-channel correlations
of real Myo recordings (adjacent pods about 0.3, opposite pods about 0.06).

**Bipolar detection.** A channel records ``φ`` at its first electrode minus ``φ`` at its second, for
every position ``z`` of the source along the fibres; its gain is the rms of that difference over the
source positions,

    g(ρ) ∝ ( ∫ [φ(√(ρ² + (z - d/2)²)) - φ(√(ρ² + (z + d/2)²))]² dz )^½,

with ``ρ`` the distance in the cross-section between the electrode pair and the muscle and ``d`` the
inter-electrode distance. Close to a muscle (ρ ≪ d) the two electrodes see different parts of it and
``g² ≈ 2 ∫ φ²``; far away (ρ ≫ d) they see almost the same potential and ``g ≈ d · rms(∂φ/∂z)`` falls
a further power of ρ faster than the monopolar potential. That differential cancellation is why a
bipolar channel picks up little from distant muscles and why a smaller inter-electrode distance
lowers crosstalk (De Luca et al. 2012, J Biomech 45:555–561). Crosstalk between channels is thus an
outcome of the geometry (muscle positions and depths, fat layer, λ, ``d``), not a free mixing matrix.

Gains are scaled so that a source at :data:`REFERENCE_DISTANCE_MM` (a superficial muscle right under the
pair, below 3 mm of fat) has gain :data:`REFERENCE_GAIN` with the nominal ``d`` and λ.
"""

from __future__ import annotations

import functools

import numpy as np
import numpy.typing as npt

from him.errors import InvalidInputError

__all__ = [
    "INTER_ELECTRODE_MM",
    "LENGTH_CONSTANT_MM",
    "REFERENCE_DISTANCE_MM",
    "REFERENCE_GAIN",
    "bipolar_pickup",
]

INTER_ELECTRODE_MM = 10.0
"""Centre-to-centre distance of the two electrodes of a bipolar pair, mm (Delsys Trigno: 10 mm)."""
LENGTH_CONSTANT_MM = 10.0
"""Nominal length constant λ of the exponential attenuation of the potential with distance, mm."""
REFERENCE_DISTANCE_MM = 8.0
"""Source distance at which the nominal gain is :data:`REFERENCE_GAIN`, mm."""
REFERENCE_GAIN = 0.6
"""Gain of a source at :data:`REFERENCE_DISTANCE_MM` for the nominal electrode and conductor."""

_N_Z = 401  # quadrature points along the fibre direction
_MIN_DISTANCE_MM = 0.5  # a source is never closer than this to the skin surface


def _check_positive(value: object, name: str) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be a number > 0 (mm), got {value!r}") from None
    if not (np.isfinite(v) and v > 0.0):
        raise InvalidInputError(f"{name} must be finite and > 0 (mm), got {value!r}")
    return v


def _raw_pickup(rho: np.ndarray, d: float, lam: float) -> np.ndarray:
    """Unscaled bipolar gain for transverse distances ``rho`` (mm), by the trapezoidal rule."""
    rho = np.maximum(rho, _MIN_DISTANCE_MM)
    # The integrand lives within a few λ (and a few ρ) of the pair; beyond, exp(-r/λ) has killed it.
    z_max = 8.0 * lam + d
    z = np.linspace(-z_max, z_max, _N_Z)
    r1 = np.hypot(rho[..., None], z - 0.5 * d)
    r2 = np.hypot(rho[..., None], z + 0.5 * d)
    diff = np.exp(-r1 / lam) / r1 - np.exp(-r2 / lam) / r2
    return np.sqrt(np.trapezoid(diff * diff, z, axis=-1))


@functools.lru_cache(maxsize=1)
def _reference() -> float:
    return float(_raw_pickup(np.array([REFERENCE_DISTANCE_MM]), INTER_ELECTRODE_MM, LENGTH_CONSTANT_MM)[0])


def bipolar_pickup(
    distance_mm: npt.ArrayLike,
    inter_electrode_mm: float = INTER_ELECTRODE_MM,
    length_constant_mm: float = LENGTH_CONSTANT_MM,
) -> np.ndarray:
    """Gain of a bipolar pair for a muscle at a given distance (see the module docstring).

    Args:
        distance_mm: distances in the cross-section between the pair and the muscle's centre, mm,
            any shape (values under 0.5 mm count as 0.5 mm).
        inter_electrode_mm: distance ``d`` between the two electrodes along the fibres, mm (> 0).
        length_constant_mm: length constant λ of the attenuation, mm (> 0).

    Returns:
        float64 gains of the shape of ``distance_mm``, ≥ 0, decreasing with distance;
        :data:`REFERENCE_GAIN` at :data:`REFERENCE_DISTANCE_MM` with the default ``d`` and λ.

    Raises:
        InvalidInputError: a non-positive or non-finite ``inter_electrode_mm`` or
            ``length_constant_mm``, or a negative or non-finite distance.
    """
    d = _check_positive(inter_electrode_mm, "inter_electrode_mm")
    lam = _check_positive(length_constant_mm, "length_constant_mm")
    rho = np.asarray(distance_mm, dtype=np.float64)
    if rho.size and not (np.all(np.isfinite(rho)) and rho.min() >= 0.0):
        bad = rho[~(np.isfinite(rho) & (rho >= 0.0))].ravel()[0]
        raise InvalidInputError(f"distance_mm must be finite and ≥ 0 (mm), got {bad!r}")
    return REFERENCE_GAIN * _raw_pickup(rho, d, lam) / _reference()
