"""finger_lq: optimal control of a fingertip's transition from free motion to contact force.

An implementation of Li & Valero-Cuevas, "Linear Quadratic Optimal Control of Contact
Transition with Fingertip": the n-link planar finger, free-motion iLQR (Theorem 1), the
contact-constrained LQ regulator (Theorem 2) and the tapping task. The numerics live in the
C++ engine (``finger_lq._core``); this package re-exports it.

Errors: the engine raises ``finger_lq.InvalidArgument`` (a ValueError; ``.field`` names the bad field or
task key) for bad input and ``finger_lq.NumericalError`` (a RuntimeError; ``.quantity``, ``.rank``,
``.expected_rank``) when the numerics fail; ``finger_lq.Error`` is the base of both (``finger_lq.errors``).
"""
from . import errors  # noqa: F401  (first: the engine raises its classes)
from .errors import Error, InvalidArgument, NumericalError  # noqa: F401
from ._core import (  # noqa: F401
    Chain,
    ChainParams,
    Constraint,
    __version__,
    constrained_dynamics,
    constraint_jacobian,
    contact_dynamics,
    free_dynamics,
    free_dynamics_batch,
    free_dynamics_numdiff,
)
# The hybrid simulator (sim/): a Python callable or a native policy (IlqrPolicy, ConstrainedLqController, a
# SwitchedPolicy of them: run in C++) as the policy, numpy arrays out.
from ._core import (  # noqa: F401,E402
    ContactEvent,
    ContactModel,
    EventKind,
    Phase,
    Sample,
    SimResult,
    SimSettings,
    SimStatus,
    SwitchedPolicy,
    apply_impact,
    simulate,
    switch_step,
)
# Free-motion iLQR (Theorem 1) and its feedback policy u = u_k - K_k (x - x_k); the free phase's extra terms
# (the surface clearance as a penalty or a constraint, the landing speed).
from ._core import (  # noqa: F401,E402
    ClearanceLagrangianOutcome,
    ClearanceLagrangianSettings,
    LandingSpeedSettings,
    SurfaceClearanceSettings,
    Ilqr,
    IlqrIteration,
    IlqrMode,
    IlqrPolicy,
    IlqrResult,
    IlqrSettings,
    IlqrStatus,
    QuadraticCost,
)
# The contact-constrained LQ regulator (Theorem 2): linearisation, realisation, Riccati, controller.
from ._core import (  # noqa: F401,E402
    INFINITE_RELATIVE_DEGREE,
    ConstrainedLqController,
    ConstrainedLqDesign,
    ConstrainedLqRollout,
    ConstrainedLqSettings,
    DaeLinearisation,
    DaeRealisation,
    EquilibriumProjection,
    LinearisationSettings,
    RealisationSettings,
    ReducedCost,
    RelativeDegrees,
    RiccatiSequence,
    SteadyStateLq,
    SteadyStateStatus,
    delayed_loop_matrix,
    delayed_loop_spectral_radius,
    design_constrained_lq,
    linearise_dae,
    project_onto_constraint,
    realise_dae,
    relative_degrees,
)
# Theorem 2 for the finger with a first-order torque lag (docs/actuator_lag.md): state z = (theta, thetadot, tau).
from ._core import (  # noqa: F401,E402
    ActuatorParams,
    LaggedConstrainedLqController,
    LaggedConstrainedLqDesign,
    LaggedDaeLinearisation,
    LaggedTerminalWeights,
    design_lagged_constrained_lq,
)
# The tapping task (section IV): config -> run -> result, the task files, and the paper's figures.
from ._core import (  # noqa: F401,E402
    ClearanceMethod,
    ContactHorizon,
    ContactSwitch,
    Discretisation,
    StabilityCheck,
    TaskConfig,
    TaskResult,
    load_task,
    load_task_yaml,
    run_task,
    task_schema,
    TorqueReference,
    WeightScaling,
)
from . import plot  # noqa: F401,E402  (matplotlib is imported only when a figure is drawn)
# Finger presets from anthropometry (Buchholz et al. 1992 lengths) beside ChainParams.paper().
from .presets import anthropometric_index_finger  # noqa: F401,E402
