//! `motion.csv` (DESIGN 10): a row per frame; columns: time, the root link's world pose
//! (position, and heading, pitch and roll in degrees: `Rz Ry Rx`), every joint DOF's angle
//! (deg), every joint DOF's required torque (N m) and utilization (empty where the DOF has no
//! strength data), and the frame's clearance (m). A free root's DOFs are in the root's pose.
//!
//! Entry point: [`motion_csv`].

use std::fmt::Write;

use crate::planner::PlanResult;
use crate::planner::Problem;

/// `motion.csv` of a plan (a header only when there is no motion).
pub fn motion_csv(problem: &Problem, result: &PlanResult) -> String {
    let fig = &problem.figure;
    let joints = fig.root_dofs().len();
    let dofs = &fig.dofs()[joints..];
    let mut s = String::from(
        "time_s,root_x_m,root_y_m,root_z_m,root_heading_deg,root_pitch_deg,root_roll_deg",
    );
    for d in dofs {
        let _ = write!(s, ",{}_deg", d.name);
    }
    for d in dofs {
        let _ = write!(s, ",{}_torque_nm", d.name);
    }
    for d in dofs {
        let _ = write!(s, ",{}_utilization", d.name);
    }
    s.push_str(",clearance_m\n");
    let Some(m) = &result.motion else {
        return s;
    };
    for (k, c) in m.frames.iter().enumerate() {
        let r = super::root_link_pose(fig, c);
        let _ = write!(
            s,
            "{:.6},{:.6},{:.6},{:.6},{:.4},{:.4},{:.4}",
            m.times_s[k],
            r[0],
            r[1],
            r[2],
            r[3].to_degrees(),
            r[4].to_degrees(),
            r[5].to_degrees()
        );
        for q in &c.q[joints..] {
            let _ = write!(s, ",{:.4}", q.to_degrees());
        }
        for t in &m.torque_nm[k][joints..] {
            let _ = write!(s, ",{t:.4}");
        }
        for u in &m.utilization[k][joints..] {
            match u {
                Some(u) => {
                    let _ = write!(s, ",{u:.5}");
                }
                None => s.push(','),
            }
        }
        let _ = writeln!(s, ",{:.6}", m.clearance_m[k]);
    }
    s
}
