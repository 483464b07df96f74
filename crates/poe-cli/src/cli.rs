//! The command line: global flags and one subcommand per variant. Doc comments become `--help`.

use crate::commands::{
    batch::BatchCommand, dynamics::DynamicsCommand, fk::FkCommand, ik::IkCommand, inspect::InspectCommand,
    jacobian::JacobianCommand, model::ModelCommand, plan::PlanCommand, retime::RetimeCommand,
    simulate::SimulateCommand, tasks::TasksCommand, view::ViewCommand,
};
use clap::{Parser, Subcommand};

const ABOUT: &str = "Product-of-Exponentials kinematics and dynamics of serial robot arms";

const LONG_ABOUT: &str = "\
Product-of-Exponentials kinematics and dynamics of serial robot arms.

Conventions (the same in every command, in text and in JSON):
  - SI units: angles in rad, lengths in m, masses in kg, time in s, torques in N·m, forces in N.
  - Twists and screw axes are (ω, v): angular part first. Wrenches are (m, f): moment first.
  - Poses are 4×4 homogeneous matrices [[R, p], [0, 0, 0, 1]], row by row, in the space
    frame {s} (the robot's base frame) unless a command says otherwise.
  - Joint vectors are comma-separated numbers, one per joint in chain order, e.g.
    --joints 0.1,0,-0.2,0,0,0,0 (spaces after the commas are fine if you quote the list).

Robot selection: the built-in Rethink Sawyer (--robot sawyer, the default), or a serial chain
read from a URDF file (--urdf FILE, optionally --base LINK and --tip LINK).

Every command prints readable text by default and JSON with --json. Bad input (a flag, a
value, a file, an output path that cannot be written) gives one message on stderr and exit
code 2. A command that runs but cannot do its job (IK does not converge, planning or the
simulation fails) gives exit code 1 and a message that names the sample and the residual.

plan and simulate write their trajectory as MCAP with -o FILE.mcap (for Foxglove and ROS 2
tools; `poe inspect FILE.mcap` summarises one), as CSV with --csv FILE and as an SVG figure
with --report FILE.svg. Output files are written only on success, atomically. Steps that can
take over a second show a spinner on stderr when it is a terminal; -q turns it off.";

/// The `poe` command line.
#[derive(Parser, Debug)]
#[command(name = "poe", version, about = ABOUT, long_about = LONG_ABOUT, propagate_version = true)]
pub struct Cli {
    /// Print JSON on stdout instead of text (numbers at full f64 precision; ±∞ as null).
    #[arg(long, global = true)]
    pub json: bool,

    /// No progress spinner and no notes on stderr (warnings and errors are still printed).
    #[arg(short, long, global = true)]
    pub quiet: bool,

    /// Largest input file read, in MiB (URDF, path and obstacle TOML, MCAP; also through `-` or a
    /// pipe) [default: 64 for URDF and TOML, 4096 for MCAP]; a longer input is an error.
    #[arg(long, global = true, value_name = "MIB",
          value_parser = clap::builder::RangedU64ValueParser::<u64>::new().range(1..=1 << 20))]
    pub max_input_mib: Option<u64>,

    #[command(subcommand)]
    pub command: Command,
}

/// What every command needs besides its own flags.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Context {
    /// Print JSON instead of text.
    pub json: bool,
    /// No progress and no notes on stderr.
    pub quiet: bool,
}

impl Cli {
    pub fn context(&self) -> Context {
        if let Some(mib) = self.max_input_mib {
            poe_io::input::set_input_cap(mib << 20);
        }
        Context { json: self.json, quiet: self.quiet }
    }
}

/// The subcommands (each one's help comes from its struct's doc comment).
#[derive(Subcommand, Debug)]
pub enum Command {
    Model(ModelCommand),
    Fk(FkCommand),
    Jacobian(JacobianCommand),
    Dynamics(DynamicsCommand),
    Ik(IkCommand),
    Plan(PlanCommand),
    Retime(RetimeCommand),
    Simulate(SimulateCommand),
    Inspect(InspectCommand),
    View(ViewCommand),
    Tasks(TasksCommand),
    Batch(BatchCommand),
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::args::Frame;
    use clap::CommandFactory;

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(std::iter::once("poe").chain(args.iter().copied()))
    }

    #[test]
    fn clap_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn negative_leading_joint_value_is_a_value_not_a_flag() {
        let cli = parse(&["fk", "--joints", "-0.1,0.2,0,0,0,0,0"]).unwrap();
        let Command::Fk(fk) = cli.command else { panic!("not fk") };
        assert_eq!(fk.joints.0, vec![-0.1, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn equals_form_and_spaces_are_accepted() {
        let cli = parse(&["jacobian", "--joints=0.1, 0, -0.2", "--frame", "body", "--json"]).unwrap();
        assert!(cli.json);
        let Command::Jacobian(j) = cli.command else { panic!("not jacobian") };
        assert_eq!(j.joints.0, vec![0.1, 0.0, -0.2]);
        assert_eq!(j.frame, Frame::Body);
    }

    #[test]
    fn json_is_global() {
        assert!(parse(&["--json", "model"]).unwrap().json);
        assert!(parse(&["model", "--json"]).unwrap().json);
        assert!(!parse(&["model"]).unwrap().json);
    }

    #[test]
    fn dynamics_defaults() {
        let cli = parse(&["dynamics", "--joints", "0,0,0,0,0,0,0"]).unwrap();
        let Command::Dynamics(d) = cli.command else { panic!("not dynamics") };
        assert_eq!(d.gravity, [0.0, 0.0, -9.81]);
        assert_eq!(d.ftip, [0.0; 6]);
        assert_eq!(d.friction, 0.0);
        assert!(d.velocities.is_none() && d.accelerations.is_none());
    }

    #[test]
    fn negative_gravity_and_friction_values_reach_the_parsers() {
        let cli = parse(&["dynamics", "--joints", "0", "--gravity", "-9.81,0,0"]).unwrap();
        let Command::Dynamics(d) = cli.command else { panic!("not dynamics") };
        assert_eq!(d.gravity, [-9.81, 0.0, 0.0]);
        let e = parse(&["dynamics", "--joints", "0", "--friction", "-1"]).unwrap_err();
        assert_eq!(e.kind(), clap::error::ErrorKind::ValueValidation);
    }

    #[test]
    fn base_and_tip_need_a_urdf() {
        assert!(parse(&["model", "--tip", "tool"]).is_err());
        assert!(parse(&["model", "--urdf", "x.urdf", "--tip", "tool"]).is_ok());
        assert!(parse(&["model", "--urdf", "x.urdf", "--robot", "sawyer"]).is_err());
    }

    #[test]
    fn plan_defaults() {
        let cli = parse(&["plan", "--to", "0.6,0.3,0.6"]).unwrap();
        let Command::Plan(p) = cli.command else { panic!("not plan") };
        assert_eq!(p.method, None); // nr with a task, si-poe on the default scenario without one
        assert_eq!(p.task.to.unwrap().rpy, None);
        assert!(p.task.duration.is_none() && p.task.dt.is_none() && p.task.start_joints.is_none());
        assert_eq!(p.task.rates().unwrap(), crate::task::Rates::Exact);
        let cli = parse(&["plan", "--to", "0.6,0.3,0.6", "--derivatives", "bezier"]).unwrap();
        let Command::Plan(p) = cli.command else { panic!("not plan") };
        assert_eq!(p.task.rates().unwrap(), crate::task::Rates::Bezier { order: 9 });
    }

    #[test]
    fn plan_accepts_unavailable_methods_and_negative_coordinates() {
        let cli = parse(&["plan", "--method", "si-poe", "--to", "-0.6,0.3,0.6,0,0,-1"]).unwrap();
        let Command::Plan(p) = cli.command else { panic!("not plan") };
        assert_eq!(p.method, Some(crate::args::Method::SiPoe));
        assert_eq!(p.task.to.unwrap().position, [-0.6, 0.3, 0.6]);
    }

    #[test]
    fn path_excludes_the_timing_flags() {
        for flag in [["--duration", "5"], ["--dt", "0.1"], ["--start-joints", "0,0,0,0,0,0,0"], ["--to", "1,2,3"]] {
            let e = parse(&["plan", "--path", "p.toml", flag[0], flag[1]]).unwrap_err();
            assert_eq!(e.kind(), clap::error::ErrorKind::ArgumentConflict, "{flag:?}");
        }
    }

    #[test]
    fn simulate_needs_a_controller_and_has_defaults() {
        let e = parse(&["simulate"]).unwrap_err();
        assert_eq!(e.kind(), clap::error::ErrorKind::MissingRequiredArgument);
        let cli = parse(&["simulate", "--controller", "ctc"]).unwrap();
        let Command::Simulate(s) = cli.command else { panic!("not simulate") };
        assert_eq!((s.seed, s.substeps, s.uncertainty, s.friction), (1, 2, None, None));
    }

    #[test]
    fn ik_needs_exactly_one_target() {
        assert_eq!(parse(&["ik"]).unwrap_err().kind(), clap::error::ErrorKind::MissingRequiredArgument);
        let both = ["ik", "--pose", "1,2,3", "--pose-matrix", "1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1"];
        assert_eq!(parse(&both).unwrap_err().kind(), clap::error::ErrorKind::ArgumentConflict);
        let cli = parse(&["ik", "--pose", "-0.5,0.2,0.4", "--position-only"]).unwrap();
        let Command::Ik(ik) = cli.command else { panic!("not ik") };
        assert!(ik.position_only && ik.pose.is_some());
    }

    #[test]
    fn output_flags_parse_on_plan_and_simulate() {
        let cli = parse(&["plan", "--to", "1,2,3", "-o", "p.mcap", "--csv", "p.csv", "--report", "p.svg"]).unwrap();
        let Command::Plan(p) = cli.command else { panic!("not plan") };
        assert_eq!(p.output.out.unwrap(), std::path::PathBuf::from("p.mcap"));
        assert_eq!(p.output.report.unwrap(), std::path::PathBuf::from("p.svg"));
        assert!(p.obstacles.is_none() && p.seed.is_none());
        let cli = parse(&["simulate", "--controller", "ctc", "--out", "s.mcap", "--obstacles", "o.toml"]).unwrap();
        let Command::Simulate(s) = cli.command else { panic!("not simulate") };
        assert_eq!(s.output.out.unwrap(), std::path::PathBuf::from("s.mcap"));
        assert!(s.output.csv.is_none() && s.obstacles.is_some());
        // -o is optional; plan parses with no task at all (and then says there is none).
        let cli = parse(&["plan"]).unwrap();
        let Command::Plan(p) = cli.command else { panic!("not plan") };
        assert!(p.output.out.is_none() && p.task.to.is_none() && p.task.path.is_none());
    }

    #[test]
    fn quiet_is_global_and_inspect_takes_a_file() {
        assert!(parse(&["-q", "model"]).unwrap().quiet);
        assert!(parse(&["model", "--quiet"]).unwrap().quiet);
        assert!(!parse(&["model"]).unwrap().context().quiet);
        let cli = parse(&["inspect", "plan.mcap", "--json", "-q"]).unwrap();
        assert!(cli.json && cli.quiet);
        let Command::Inspect(i) = cli.command else { panic!("not inspect") };
        assert_eq!(i.file, std::path::PathBuf::from("plan.mcap"));
        assert_eq!(parse(&["inspect"]).unwrap_err().kind(), clap::error::ErrorKind::MissingRequiredArgument);
    }

    #[test]
    fn joints_are_required() {
        let e = parse(&["fk"]).unwrap_err();
        assert_eq!(e.kind(), clap::error::ErrorKind::MissingRequiredArgument);
    }
}
