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

/// A joint path read from CSV (`poe retime JOINTS.csv`): N × n positions, and the times when
/// the file has them.
#[derive(Clone, Debug, PartialEq)]
pub struct JointPathFile {
    pub q: Vec<f64>,
    pub times: Option<Vec<f64>>,
}

/// Reads a joint path of a robot whose joints are `joint_names` (n of them) from CSV text:
/// one waypoint per row; `#` comments and blank lines are skipped. With a header (a first row
/// that is not all numbers) the columns are picked by name: `t` (or `time`) for the times, and
/// `q1..qn` or the joint names for the positions — so `poe plan --csv` files are read as they
/// are. Without a header, a row has n values (positions) or n + 1 (t, then positions).
///
/// # Errors
/// A message naming the line and column: a missing column, a row of another width, a value that
/// is not a finite number, or fewer than two rows.
pub fn read_joint_path(text: &str, joint_names: &[String]) -> Result<JointPathFile, String> {
    let n = joint_names.len();
    let mut rows = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
        .map(|(i, l)| (i, l.split(',').map(str::trim).collect::<Vec<_>>()))
        .peekable();
    let Some((_, first)) = rows.peek().cloned() else {
        return Err("the file has no rows".to_string());
    };
    let header = first.iter().any(|f| f.parse::<f64>().is_err());
    let (t_col, q_cols, width) = if header {
        rows.next();
        let find = |names: &[&str]| first.iter().position(|h| names.iter().any(|n| h.eq_ignore_ascii_case(n)));
        let t_col = find(&["t", "time"]);
        let mut q_cols = Vec::with_capacity(n);
        for (i, name) in joint_names.iter().enumerate() {
            let q = format!("q{}", i + 1);
            let col = find(&[q.as_str()]).or_else(|| find(&[name.as_str()])).ok_or_else(|| {
                format!(
                    "the header has no column q{} or {name} for joint {} (it has: {})",
                    i + 1,
                    i + 1,
                    first.join(",")
                )
            })?;
            q_cols.push(col);
        }
        (t_col, q_cols, first.len())
    } else if first.len() == n {
        (None, (0..n).collect(), n)
    } else if first.len() == n + 1 {
        (Some(0), (1..=n).collect(), n + 1)
    } else {
        return Err(format!(
            "line 1 has {} values: expected {n} joint positions, or t and {n} positions, or a header row",
            first.len()
        ));
    };
    let (mut q, mut times) = (Vec::new(), Vec::new());
    for (line, fields) in rows {
        if fields.len() != width {
            return Err(format!("line {line} has {} values, expected {width}", fields.len()));
        }
        let value = |c: usize| -> Result<f64, String> {
            let x: f64 = fields[c]
                .parse()
                .map_err(|_| format!("line {line} column {}: '{}' is not a number", c + 1, fields[c]))?;
            if x.is_finite() { Ok(x) } else { Err(format!("line {line} column {}: {x} is not finite", c + 1)) }
        };
        if let Some(c) = t_col {
            times.push(value(c)?);
        }
        for &c in &q_cols {
            q.push(value(c)?);
        }
    }
    if q.len() < 2 * n.max(1) {
        return Err(format!("expected at least two waypoints, got {}", q.len() / n.max(1)));
    }
    Ok(JointPathFile { q, times: t_col.map(|_| times) })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        vec!["a".into(), "b".into()]
    }

    #[test]
    fn joint_paths_are_read_with_or_without_header_and_times() {
        let plain = read_joint_path("0,1\n# comment\n\n2,3\n", &names()).unwrap();
        assert_eq!(plain, JointPathFile { q: vec![0.0, 1.0, 2.0, 3.0], times: None });
        let timed = read_joint_path("0,0,1\n0.5,2,3\n", &names()).unwrap();
        assert_eq!(timed.times, Some(vec![0.0, 0.5]));
        // A plan CSV: columns by name, the rest ignored.
        let plan = read_joint_path("t,q1,q2,qd1,qd2\n0,1,2,9,9\n1,3,4,9,9\n", &names()).unwrap();
        assert_eq!(plan, JointPathFile { q: vec![1.0, 2.0, 3.0, 4.0], times: Some(vec![0.0, 1.0]) });
        let by_name = read_joint_path("b,a\n1,2\n3,4\n", &names()).unwrap();
        assert_eq!(by_name.q, vec![2.0, 1.0, 4.0, 3.0]);
    }

    #[test]
    fn bad_joint_paths_name_the_line() {
        let e = |t: &str| read_joint_path(t, &names()).unwrap_err();
        assert!(e("").contains("no rows"));
        assert!(e("0,1,2,3\n").contains("line 1 has 4 values"));
        assert!(e("0,1\n2\n").contains("line 2 has 1 values"));
        assert!(e("0,1\n2,x\n").contains("line 2 column 2: 'x'"));
        assert!(e("0,1\n2,NaN\n").contains("not finite"));
        assert!(e("0,1\n").contains("at least two"));
        assert!(e("t,q1\n0,1\n1,2\n").contains("no column q2 or b"));
    }
}
