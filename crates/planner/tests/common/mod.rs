//! What several planner test files share.
#![allow(dead_code, clippy::unwrap_used)]

use handey_kinematics::{Robot, Table, TableSettings, ToolSpec};
use handey_scene::Scene;

/// A small orientation-range table for `robot` and the scene's gripper (a tenth of a
/// second): the kinematic constraint is exact at the planner's resolution whatever the table
/// (it proves what the table leaves open), so a coarse table plans the same grasps as the
/// default one, only more slowly.
pub fn small_table(robot: &Robot, scene: &Scene) -> Table {
    let tool = ToolSpec {
        name: "planner-test".to_string(),
        fingerprint: scene.gripper.fingerprint(),
        source: "fixtures/grippers/parallel-jaw.ron".to_string(),
        pose_flange_gripper: scene.gripper.pose_flange_gripper(),
    };
    let settings = TableSettings {
        cell: 0.2,
        normals: 24,
        theta_bins: 8,
        refine: 0,
    };
    Table::build(robot, &tool, &settings, |_| {}).unwrap()
}
