//! How the CLI loads a robot: the URDF's `package://` search path and the chain's tip link
//! (shared by `plan`, `cspace` and `tables`).

use std::path::{Path, PathBuf};

use clap::Args;
use handey_kinematics::{OpwSource, Robot, RobotSpec, UrdfOptions};

use crate::CliError;

/// Options naming where a URDF's packages are and where its chain ends.
#[derive(Args, Debug, Clone, Default)]
pub struct RobotArgs {
    /// A folder searched for the URDF's `package://` packages (repeatable; searched in order,
    /// before the folders of $ROS_PACKAGE_PATH).
    #[arg(long = "package-path", value_name = "DIR")]
    pub package_path: Vec<PathBuf>,
    /// The link that ends the arm's chain (its frame is where the gripper is mounted)
    /// [default: the end of the longest revolute chain, then a fixed tail such as `tool0`].
    #[arg(long = "tip-link", value_name = "LINK")]
    pub tip_link: Option<String>,
    /// For a 7-joint arm (a Franka Panda): the value joint 7 is held at, radians; handey
    /// drives the arm as six joints [default: the middle of joint 7's range].
    #[arg(long = "joint7", value_name = "RAD", allow_negative_numbers = true)]
    pub joint7: Option<f64>,
}

impl RobotArgs {
    /// The URDF loading options: these flags, then `ROS_PACKAGE_PATH` from the environment.
    pub fn urdf_options(&self) -> UrdfOptions {
        UrdfOptions {
            package_path: self.package_path.clone(),
            tip_link: self.tip_link.clone(),
            lock: self
                .joint7
                .map(|value| handey_kinematics::JointLock { joint: None, value }),
            ..UrdfOptions::from_environment()
        }
    }

    /// Loads the robot of `urdf` with these options (the OPW parameters from a `.opw.ron`
    /// beside the URDF when one exists, else derived from the URDF).
    ///
    /// # Errors
    /// [`CliError::Kinematics`](CliError) with the loader's message (the file, link or joint
    /// and what to fix).
    pub fn load(&self, urdf: &Path) -> Result<Robot, CliError> {
        let spec = RobotSpec {
            urdf: urdf.to_path_buf(),
            options: self.urdf_options(),
            opw: OpwSource::Auto,
        };
        Ok(Robot::load(&spec)?)
    }
}
