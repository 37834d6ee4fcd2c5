//! `motion.csv` (DESIGN 10): a row per frame; columns: time, root pose, every DOF's angle
//! (deg), every DOF's required torque (N m) and utilization (empty where the DOF has no strength
//! data), and the frame's clearance (m).
//!
//! Entry point: [`motion_csv`].

use std::fmt::Write;

use crate::planner::PlanResult;
use crate::planner::Problem;

/// `motion.csv` of a plan (a header only when there is no motion).
pub fn motion_csv(problem: &Problem, result: &PlanResult) -> String {
    let dofs = problem.figure.dofs();
    let mut s = String::from("time_s,root_x_m,root_y_m,root_z_m,root_heading_deg");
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
        let _ = write!(
            s,
            "{:.6},{:.6},{:.6},{:.6},{:.4}",
            m.times_s[k],
            c.root.x_m,
            c.root.y_m,
            c.root.z_m,
            c.root.heading_rad.to_degrees()
        );
        for q in &c.q {
            let _ = write!(s, ",{:.4}", q.to_degrees());
        }
        for t in &m.torque_nm[k] {
            let _ = write!(s, ",{t:.4}");
        }
        for u in &m.utilization[k] {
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
