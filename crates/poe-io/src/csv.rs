//! The plan as CSV (`poe plan --csv`, `Plan.write_csv` in the wheel).

use poe_ik::plan::Plan;
use std::io::Write;

/// Writes the plan as CSV with the header `t,q1..qn,qd1..qdn,qdd1..qddn,tau1..taun,x,y,z`
/// (x, y, z: the tool position reached, in {s}, m). Numbers in shortest round-trip form.
pub fn write_plan(plan: &Plan, mut w: impl Write) -> std::io::Result<()> {
    let n = plan.trajectory.dof;
    let mut header = vec!["t".to_string()];
    for prefix in ["q", "qd", "qdd", "tau"] {
        header.extend((1..=n).map(|i| format!("{prefix}{i}")));
    }
    header.extend(["x", "y", "z"].map(String::from));
    writeln!(w, "{}", header.join(","))?;
    for k in 0..plan.trajectory.len() {
        let mut row = vec![plan.trajectory.t[k].to_string()];
        for x in
            plan.trajectory.q(k).iter().chain(plan.trajectory.qd(k)).chain(plan.trajectory.qdd(k)).chain(plan.tau(k))
        {
            row.push(x.to_string());
        }
        row.extend(plan.achieved[k].translation.iter().map(|x| x.to_string()));
        writeln!(w, "{}", row.join(","))?;
    }
    Ok(())
}
