"""The excitation mission: legs that make a bag rich enough to identify the main coefficients.

Each leg holds one command for its duration; between legs the command steps. The
order follows what each step excites (model notes sections 3-7):

- frequency steps (0.6, 1.2, 0.9 Hz, offset 0): surge from rest and between speeds,
  the balance of tail thrust (``tail.link_length``) against surge drag
  (``damping.X_u``, ``damping.X_uu``) and surge added mass (``added_mass.X_udot``);
  the servos' lag and slew grow with the beat frequency;
- an offset doublet (+10, -10, 0 deg at 1 Hz): yaw and sway, ``damping.N_r``,
  ``damping.N_rr``, ``damping.Y_v``, ``added_mass.N_rdot``;
- fin steps (+20, -15 deg): heave and pitch, the fin fits
  (``pectoral_fins.lift_slope`` ...), ``damping.Z_w``, ``damping.M_q``;
- weight steps (+-30 mm): the pitch restoring moment, ``restoring.BG``, ``damping.M_q``.

Between the steps the fins sit at their zero-lift angle, so the shark holds depth.
"""

from __future__ import annotations

from dataclasses import dataclass

# The fins' zero-lift angle, -C_L(0)/C_L' = 0.198/2.022 rad = 5.6 deg (paper's CFD fit).
TRIM_DEG = 5.6


@dataclass(frozen=True)
class Leg:
    """One command held for ``duration`` s: gait frequency (Hz), offset and fin angle (deg), weight (m)."""

    name: str
    duration: float
    frequency: float
    offset_deg: float = 0.0
    fin_deg: float = TRIM_DEG
    weight: float = 0.0


EXCITATION = (
    Leg('surge_0.6Hz', 8.0, 0.6),
    Leg('surge_1.2Hz', 10.0, 1.2),
    Leg('surge_0.9Hz', 6.0, 0.9),
    Leg('yaw_port', 6.0, 1.0, offset_deg=10.0),
    Leg('yaw_starboard', 6.0, 1.0, offset_deg=-10.0),
    Leg('yaw_straight', 4.0, 1.0),
    Leg('fin_dive', 5.0, 1.0, fin_deg=20.0),
    Leg('fin_climb', 5.0, 1.0, fin_deg=-15.0),
    Leg('weight_fore', 6.0, 1.0, weight=0.03),
    Leg('weight_aft', 6.0, 1.0, weight=-0.03),
)

# What each group of coefficients needs to be seen in a run: said when a fit cannot tell it.
MANEUVERS = {
    'damping.X_': 'frequency steps (surge from rest and between beat frequencies)',
    'added_mass.X_': 'frequency steps (surge from rest and between beat frequencies)',
    'tail.': 'frequency steps (surge from rest and between beat frequencies)',
    'damping.Y_': 'offset doublets (turns to port and starboard)',
    'damping.N_': 'offset doublets (turns to port and starboard)',
    'added_mass.Y_': 'offset doublets (turns to port and starboard)',
    'added_mass.N_': 'offset doublets (turns to port and starboard)',
    'damping.K_': 'offset doublets at speed with the fins off trim (roll couples through the fins)',
    'added_mass.K_': 'offset doublets at speed with the fins off trim (roll couples through the fins)',
    'damping.Z_': 'pectoral fin steps (dive and climb)',
    'damping.M_': 'pectoral fin steps and weight steps (pitch)',
    'added_mass.Z_': 'pectoral fin steps (dive and climb)',
    'added_mass.M_': 'pectoral fin steps and weight steps (pitch)',
    'pectoral_fins.': 'pectoral fin steps (dive and climb)',
    'stabilizer.': 'pectoral fin steps (dive and climb)',
    'restoring.': 'weight steps (the moved centre of gravity against BG)',
    'barycenter.': 'weight steps (the moved centre of gravity against BG)',
    'joint_servo.': 'frequency steps up to 1.2 Hz and offset doublets (servo lag and slew)',
    'fin_servo.': 'pectoral fin steps (servo lag and slew)',
}


def maneuver_for(name: str) -> str:
    """The maneuver that excites coefficient ``name`` (a dotted parameter key)."""
    for prefix, maneuver in MANEUVERS.items():
        if name.startswith(prefix):
            return maneuver
    return 'the full excitation mission (shark-launch --excite)'
