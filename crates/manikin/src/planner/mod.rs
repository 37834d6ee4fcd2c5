//! The planner: the report's computation and playback phases (sections 4 to 9; DESIGN 5 to 8).
//!
//! Entry point: [`plan`] (a [`Problem`] and [`Settings`] in, a [`PlanResult`] out). The
//! planner knows nothing of task files: the task module builds a problem from one, and callers
//! can build one by hand. Modules, by the report's algorithm names:
//! * [`control`]: the Control algorithm A1, over the tree: planar path, then branch b0, then each
//!   branch in order, the first group of each parameterized by the previous branch's
//!   reparameterized path (FREEANGLES_i, s_i).
//! * [`sequential`]: the Sequential algorithm A2, the groups of one branch in turn.
//! * [`basic`]: the Basic algorithm A3 for one group: its lattice, free-cell test, path table.
//! * [`search`]: the search the Basic algorithm runs: the lattice, Lozano-Perez regions, A*.
//! * [`planar`]: the Planar algorithm ASUB1, the whole figure on the floor.
//! * [`playback`]: the Playback algorithm A4 (A4a, A4b), frames from the chain of tables.
//! * [`connect`]: beyond the report, RRT-Connect in the whole space when the decomposition
//!   finds no path under every grouping scheme.
//! * [`gait`]: the floor path walked in steps, after the refinement, where the root moves.
//! * [`moves`]: a sequence of moves (a climb: one limb at a time to a new hold), planned in turn.
//! * [`chain`]: the chain of (q, t) tables these build and read.
//! * [`stage`]: the free-cell rule of a stage, and each worker's scratch.
//! * [`problem`], [`settings`]: what to plan and how.
//! * [`result`]: what planning returns.
//!
//! "No path" is a [`PlanStatus`] with its reason (which group, the free fraction of the part of
//! its space the search evaluated, whether start and goal are disconnected), not an error.

pub mod basic;
pub mod chain;
pub mod connect;
pub mod control;
pub mod gait;
pub mod moves;
pub mod planar;
pub mod playback;
pub mod problem;
pub mod quality;
pub mod refine;
pub mod result;
pub mod search;
pub mod sequential;
pub mod settings;
pub mod stage;

pub use chain::Chain;
pub use control::{plan, plan_with};
pub use problem::{Problem, ProblemError};
pub use result::{Motion, PlanResult, PlanStats, PlanStatus, Progress, ProgressEntry, StageStats};
pub use search::SearchFailure;
pub use settings::{
    MotionSettings, Projection, SearchMode, Settings, SettingsError, StrengthWeights,
    UnknownSearchMode,
};
