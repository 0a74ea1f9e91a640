"""The keys of controller and estimator design files, in tables.

:mod:`tethercontrol.design.files` reads every design through these tables, and the
documentation's file-format page is generated from them: a key, its unit, its default, what it
allows and what it means are written once, here. Units: ``orbital rates`` are multiples of the
orbital rate Omega (a rate d/dtheta); ``-`` is a pure number.
"""

from __future__ import annotations

import math

from ..problem.keys import REQUIRED, Key

__all__ = ["ACTUATOR_KEYS", "BRYSON_RANGE", "DESIGN_KEYS", "ESTIMATOR_KEYS", "FADING_KEYS",
           "ISOLATION_KEYS",
           "LAW_ACTUATOR", "LAW_KEYS", "LAWS", "PROGRAM_LAWS", "SAMPLE_PERIOD_RANGE_S",
           "SIGMA_POINT_KEYS", "UKF_GATING_KEYS"]

#: the shipped laws, and the actuator each drives
LAW_ACTUATOR = {"onoff": "tension", "rate-damping": "tension", "lqr-tension": "tension",
                "lqr-reel-rate": "reel-rate", "retrieval-lqr": "reel-rate", "rupp": "tension",
                "mpc-tension": "tension", "mpc-reel-rate": "reel-rate"}
LAWS = tuple(LAW_ACTUATOR)
#: laws that follow the case's reel program (the others hold a fixed-length equilibrium)
PROGRAM_LAWS = ("retrieval-lqr", "rupp")
#: Bryson's-rule excursions (``max_*``) accepted: their weights 1/max^2 then stay within 32
#: decades, where the Riccati solvers keep their digits; angles also at most pi
BRYSON_RANGE = (1e-8, 1e8)
#: a sampled law's period [s]: at least 1 ms, below a day (and, bound to a case, below a tenth
#: of its orbital period: see :func:`tethercontrol.design.laws.bind_design`)
SAMPLE_PERIOD_RANGE_S = (1e-3, 86400.0)

DESCRIPTION = Key("description", "-", "", "one line shown by `tethercontrol design` and in the "
                  "reports", kind="text")

#: the top level of a controller design (besides the [actuator] and [parameters] tables)
DESIGN_KEYS = [
    DESCRIPTION,
    Key("law", "-", REQUIRED, "the feedback law", kind="choice", choices=LAWS),
    Key("sample_period_s", "s", REQUIRED, "zero-order-hold period of the law; 0: a "
        "continuous-time law, evaluated inside the right-hand side (no lag, no acceleration "
        "limit, not onoff)", *SAMPLE_PERIOD_RANGE_S, high_open=True, zero=True),
]

#: ``[actuator]`` by ``kind``
ACTUATOR_KEYS = {
    "tension": [
        Key("kind", "-", REQUIRED, "an ideal tension servo: it delivers its command whatever the "
            "tether's strain, paying out or reeling in as needed", kind="choice",
            choices=("tension",)),
        Key("tension_max_n", "N", REQUIRED, "delivered tension limited to [0, tension_max_n]",
            0.0, None, low_open=True),
        Key("lag_s", "s", REQUIRED, "time constant of the servo's first-order lag (0: none)",
            0.0, None),
    ],
    "reel-rate": [
        Key("kind", "-", REQUIRED, "a reel: the command is the rate of the unstretched length "
            "dL0/dt", kind="choice", choices=("reel-rate",)),
        Key("reel_rate_max_m_s", "m/s", REQUIRED, "|dL0/dt| limit", 0.0, None, low_open=True),
        Key("reel_accel_max_m_s2", "m/s^2", REQUIRED, "|d2L0/dt2| limit: the rate ramps to "
            "its command at this acceleration (inf: at once, as a continuous-time law needs)",
            0.0, None, low_open=True, infinite=True),
    ],
}


def _bryson(name: str, unit: str, text: str) -> Key:
    high = math.pi if name.endswith("_rad") else BRYSON_RANGE[1]
    return Key(name, unit, REQUIRED, f"Bryson's rule, the largest acceptable {text}",
               BRYSON_RANGE[0], high)


_RADIAL = [
    Key("length_frequency", "orbital rates", REQUIRED, "natural frequency w_r of the radial PD "
        "on the total tension: k_p = 3 + w_r^2, k_d = 2 zeta_r w_r", 0.0, None, low_open=True),
    Key("length_damping_ratio", "-", REQUIRED, "damping ratio zeta_r of the radial PD", 0.0,
        None, low_open=True),
]
_LQR_TENSION = [
    _bryson("max_alpha_rad", "rad", "pitch excursion"),
    _bryson("max_gamma_rad", "rad", "roll excursion"),
    _bryson("max_length_fraction", "-", "distance excursion dL / L"),
    _bryson("max_alpha_dtheta", "orbital rates", "pitch rate"),
    _bryson("max_gamma_dtheta", "orbital rates", "roll rate"),
    _bryson("max_length_rate_fraction", "-", "distance rate (dL/dtheta) / L"),
]
_LQR_REEL = _LQR_TENSION + [
    _bryson("max_unstretched_fraction", "-", "reel-length excursion dL0 / L"),
    _bryson("max_tension_fraction", "-", "tension excursion of each tether, as a fraction of "
            "its static tension (a weight on its stretch, the elastic mode)"),
    _bryson("max_reel_rate_fraction", "-", "reel rate (dL0/dtheta) / L"),
]

_MPC = [
    Key("horizon_samples", "samples", REQUIRED, "prediction horizon N, in sample periods", 1,
        10000, kind="integer"),
    Key("terminal_cost", "-", "lqr", "cost of the last predicted state: the LQR's Riccati "
        "solution (the program is then the LQR where no constraint binds) or none",
        kind="choice", choices=("lqr", "none")),
    Key("max_strain_fraction", "-", None, "keep each tether's strain below this fraction of "
        "its breaking strain (none: no strain bound)", 0.0, 1.0, low_open=True),
    Key("soft_weight", "-", 1e6, "weight of a softened constraint's violation, relative to the "
        "rest tension, against Bryson's weights", 0.0, 1e12, low_open=True),
]

#: where an LQR regulates on an eccentric orbit (:mod:`tethercontrol.loop.reference`)
_REFERENCE = Key("reference", "-", "vertical", "on an eccentric orbit, regulate about the local "
                 "vertical (the rest state the law is designed about) or about the periodic "
                 "libration (tethercontrol.linear.floquet; a tension law then adds the "
                 "libration's tensions as a feedforward; the same on a circular orbit)",
                 kind="choice", choices=("vertical", "periodic"))

#: ``[parameters]`` by law
LAW_KEYS = {
    "onoff": [
        Key("hysteresis_dtheta", "orbital rates", REQUIRED, "switching band on the pitch rate "
            "(times the largest distance between attachments, with N tethers)", 0.0, None),
        Key("min_dwell_s", "s", REQUIRED, "no switch within this time of the last", 0.0, None),
        *_RADIAL,
    ],
    "rate-damping": [
        Key("pitch_damping_ratio", "-", REQUIRED, "linear pitch damping ratio before the "
            "tensions saturate", 0.0, None, low_open=True),
        Key("roll_damping_ratio", "-", None, "linear roll damping ratio (default: the pitch "
            "one; acts where an attachment is out of the orbital plane)", 0.0, None,
            low_open=True),
        *_RADIAL,
    ],
    "lqr-tension": _LQR_TENSION + [
        _bryson("max_tension_fraction", "-", "tension command of each tether, as a fraction of "
                "the static total tension"),
        _REFERENCE,
    ],
    "lqr-reel-rate": _LQR_REEL + [_REFERENCE],
    "retrieval-lqr": _LQR_REEL + [
        Key("pitch_offset_rad", "rad", REQUIRED, "retrieval: the pitch at which the Coriolis "
            "torque is held; caps the program's rate at 0.75 sin(2 offset)", 0.0, math.pi / 4,
            low_open=True, high_open=True),
        Key("deployment_pitch_offset_rad", "rad", REQUIRED, "the same for deployment",
            0.0, math.pi / 4, low_open=True, high_open=True),
        Key("start_ramp_s", "s", REQUIRED, "the rate and the pitch reference rise from 0 to "
            "theirs over this time", 0.0, None, low_open=True),
        Key("sharing_time_s", "s", REQUIRED, "the differential reel rates even out the "
            "tethers' strains in about this time", 0.0, None, low_open=True),
        Key("schedule_length_ratio", "-", REQUIRED, "the gain schedule spans the initial "
            "length divided and multiplied by this", 1.0, None, low_open=True),
        Key("schedule_points", "-", REQUIRED, "frozen lengths at which the LQR is designed",
            2, 200, kind="integer"),
    ],
    "rupp": list(_RADIAL),
    "mpc-tension": _LQR_TENSION + [
        _bryson("max_tension_fraction", "-", "tension command of each tether, as a fraction of "
                "the static total tension"),
    ] + _MPC,
    "mpc-reel-rate": _LQR_REEL + _MPC + [
        Key("tension_max_n", "N", None, "largest tension of each tether (softened; none: no "
            "bound but the strain's); above the rest tension", 0.0, None, low_open=True,
            infinite=True),
    ],
}

_ESTIMATOR_TOP = [
    DESCRIPTION,
    Key("estimator", "-", REQUIRED, "filterpy's extended or unscented Kalman filter",
        kind="choice", choices=("ekf", "ukf")),
    Key("state", "-", "spherical", "the filter's state: (alpha, gamma, l, rates) or Cartesian, "
        "optionally with one bias per tension sensor (the ukf: spherical only)", kind="choice",
        choices=("spherical", "spherical+bias", "cartesian", "cartesian+bias")),
]

#: the estimator file: the top level and its tables (``gating`` is the EKF's; the UKF's is
#: :data:`UKF_GATING_KEYS`)
ESTIMATOR_KEYS = {
    "": _ESTIMATOR_TOP,
    "sensors": [
        Key("rate_hz", "Hz", REQUIRED, "tension readings per second, one sensor per tether",
            1e-3, 1e3, low_open=True),
        Key("tension_sigma_n", "N", REQUIRED, "standard deviation of the readings' Gaussian noise",
            0.0, 1e3, high_open=True),
        Key("tension_bias_n", "N", REQUIRED, "constant bias of every reading", -1e3, 1e3,
            high_open=True),
        Key("quantization_n", "N", REQUIRED, "reading step (0: none)", 0.0, 1e3, high_open=True),
        Key("encoders", "-", REQUIRED, "reel-length encoders (needed by laws on tension servos)",
            kind="boolean"),
        Key("encoder_sigma_m", "m", REQUIRED, "encoder noise", 0.0, 1e3, low_open=True,
            high_open=True),
    ],
    "noise": [
        Key("measurement_sigma_n", "N", REQUIRED, "the readings' noise the filter assumes (R)",
            0.0, 1e3, low_open=True, high_open=True),
        Key("process_accel_psd", "(m/s^2)^2/Hz", REQUIRED, "unmodelled acceleration per axis "
            "(Q, filterpy's Q_continuous_white_noise)", 0.0, 1.0, high_open=True),
        Key("bias_walk_psd", "N^2/s", REQUIRED, "random walk of the bias states", 0.0, 1e3,
            high_open=True),
    ],
    "initial": [
        Key("alpha_sigma_rad", "rad", REQUIRED, "1-sigma of the initial pitch estimate", 0.0,
            math.pi, low_open=True, high_open=True),
        Key("alpha_dtheta_sigma", "orbital rates", REQUIRED, "1-sigma of the pitch rate", 0.0,
            10.0, low_open=True, high_open=True),
        Key("gamma_sigma_rad", "rad", REQUIRED, "1-sigma of roll, where roll is estimated", 0.0,
            math.pi / 2, low_open=True, high_open=True),
        Key("gamma_dtheta_sigma", "orbital rates", REQUIRED, "1-sigma of the roll rate", 0.0,
            10.0, low_open=True, high_open=True),
        Key("length_sigma_m", "m", REQUIRED, "1-sigma of the distance", 0.0, 1e5, low_open=True,
            high_open=True),
        Key("length_rate_sigma_m_s", "m/s", REQUIRED, "1-sigma of the distance rate", 0.0, 1e3,
            low_open=True, high_open=True),
        Key("bias_sigma_n", "N", REQUIRED, "1-sigma of each bias state", 0.0, 1e3,
            low_open=True, high_open=True),
        Key("alpha_error_rad", "rad", REQUIRED, "the estimate starts this far from the true "
            "pitch", -math.pi, math.pi, high_open=True),
        Key("alpha_dtheta_error", "orbital rates", REQUIRED, "and this far in pitch rate",
            -10.0, 10.0, high_open=True),
        Key("roll", "-", "estimated", '"known": roll taken as known from its start (1-sigma '
            '1e-4, a consider state no reading moves); "estimated" from its prior; "auto": '
            "estimated where an attachment is out of the orbital plane", kind="choice",
            choices=("auto", "known", "estimated")),
        Key("gamma_error_rad", "rad", 0.0, "initial roll error, where roll is estimated",
            -math.pi / 2, math.pi / 2, high_open=True),
        Key("gamma_dtheta_error", "orbital rates", 0.0, "initial roll-rate error", -10.0, 10.0,
            high_open=True),
    ],
    "gating": [
        Key("gate_probability", "-", REQUIRED, "a reading whose innovation lies outside this "
            "probability of its predicted distribution is left out of the update", 0.0, 1.0,
            low_open=True, high_open=True),
        Key("divergence_window", "samples", REQUIRED, "divergence is reported after three "
            "consecutive blocks of this many samples with the NIS above its 99.9 % bound", 2,
            None, kind="integer"),
        Key("update", "-", "linearized", '"censored": the Tobit update of each reading (the '
            'shipped designs); "linearized": filterpy\'s update; "iterated": the iterated EKF',
            kind="choice", choices=("linearized", "iterated", "censored")),
        Key("iterations", "-", 1, "relinearizations of the iterated update", 1, 50,
            kind="integer"),
    ],
}

#: the UKF's ``[gating]``: it gates no reading
UKF_GATING_KEYS = [
    ESTIMATOR_KEYS["gating"][1],
    Key("update", "-", "unscented", '"censored": the Tobit update on the sigma points\' '
        'unclipped tensions (shipped); "unscented": filterpy\'s update', kind="choice",
        choices=("unscented", "censored")),
]

#: the UKF's ``[sigma_points]``: Merwe's scaled sigma points (filterpy)
SIGMA_POINT_KEYS = [
    Key("alpha", "-", REQUIRED, "spread of the points", 0.0, 1.0, low_open=True),
    Key("beta", "-", REQUIRED, "prior knowledge of the distribution (2: Gaussian)", 0.0, None),
    Key("kappa", "-", REQUIRED, "secondary scaling; n + kappa > 0 with n = 6 states", -6.0,
        None, low_open=True),
]

#: the EKF's optional ``[fading]`` (any update and state; the ukf has none): all three
FADING_KEYS = [
    Key("memory_samples", "samples", REQUIRED, "the normalized innovations squared are "
        "averaged with weight 1/memory_samples on the newest", 1.0, 1e4, high_open=True),
    Key("threshold", "-", REQUIRED, "the prior is inflated where the average exceeds this "
        "(a consistent filter's averages 1)", 1.0, 100.0, low_open=True, high_open=True),
    Key("max_factor", "-", REQUIRED, "largest inflation per sample", 1.0, 100.0,
        low_open=True, high_open=True),
]

#: ``[isolation]``: the watch that finds a faulty tension sensor from its innovations
#: (:mod:`tethercontrol.estimation.isolation`); without the table, these defaults
ISOLATION_KEYS = [
    Key("enabled", "-", True, "watch the sensors and leave a faulty one out of the updates",
        kind="boolean"),
    Key("window_samples", "samples", 30, "readings per block of the two tests", 10, 10000,
        kind="integer"),
    Key("false_alarm_probability", "-", 1e-6, "chance per block and test that a sound sensor "
        "fails it, for a consistent filter", 0.0, 0.01, low_open=True),
]
