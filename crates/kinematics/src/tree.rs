//! The URDF's kinematic tree: links and joints checked to form one tree, the serial chain from
//! the root to the tip link (named by the caller or chosen by the default rule), and what
//! becomes of the links off that chain (folded into a chain link, or ignored).
//!
//! Default tip: the chain is the path from the root with the most revolute/continuous joints
//! among the paths made of revolute, continuous and fixed joints only; ties go to the path
//! whose joints come first in the file (comparing the paths' joints one by one, by their
//! position among the URDF's `<joint>` elements). From the last moving link of that path the
//! flange is a link named `tool0` reachable through fixed joints only (the ROS-Industrial
//! convention, REP 199), else the end of the run of fixed joints that follows while there is
//! exactly one fixed child joint (it stops where fixed joints branch).

use std::collections::BTreeMap;

use crate::error::{KinematicsError, Result};

/// What a joint is to the chain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum JointRole {
    /// Revolute or continuous: a chain joint that moves.
    Rotary,
    /// Fixed: folded.
    Fixed,
    /// Prismatic, floating, planar, spherical: never on the chain.
    Other,
}

pub(crate) fn role(joint: &urdf_rs::Joint) -> JointRole {
    match joint.joint_type {
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointRole::Rotary,
        urdf_rs::JointType::Fixed => JointRole::Fixed,
        _ => JointRole::Other,
    }
}

pub(crate) fn kind_name(joint: &urdf_rs::Joint) -> &'static str {
    match joint.joint_type {
        urdf_rs::JointType::Revolute => "revolute",
        urdf_rs::JointType::Continuous => "continuous",
        urdf_rs::JointType::Prismatic => "prismatic",
        urdf_rs::JointType::Fixed => "fixed",
        urdf_rs::JointType::Floating => "floating",
        urdf_rs::JointType::Planar => "planar",
        urdf_rs::JointType::Spherical => "spherical",
    }
}

/// A branch off the chain that holds an actuated joint, left out of the model.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct IgnoredBranch {
    /// The joint where the branch leaves the chain's rigid bodies (the first non-fixed joint).
    pub joint: String,
    /// Its type ("prismatic", "revolute", ...).
    pub kind: &'static str,
    /// The link it hangs from.
    pub parent: String,
    /// Every link of the branch, in depth-first order.
    pub links: Vec<String>,
}

/// The tree of a URDF: indices into `robot.links` / `robot.joints`.
pub(crate) struct Tree<'a> {
    pub(crate) robot: &'a urdf_rs::Robot,
    pub(crate) root: usize,
    /// Parent joint of each link (`None` for the root).
    pub(crate) parent: Vec<Option<usize>>,
    /// Child joints of each link, in file order.
    pub(crate) children: Vec<Vec<usize>>,
    /// Link index of each joint's child.
    pub(crate) child_of: Vec<usize>,
    /// Link index of each joint's parent.
    pub(crate) parent_of: Vec<usize>,
}

impl<'a> Tree<'a> {
    /// Checks that the links and joints form one tree.
    pub(crate) fn new(robot: &'a urdf_rs::Robot, source: &str) -> Result<Self> {
        let unsupported = |problem: String| KinematicsError::UnsupportedChain {
            urdf: source.to_string(),
            problem,
        };
        let mut index: BTreeMap<&str, usize> = BTreeMap::new();
        for (i, link) in robot.links.iter().enumerate() {
            if index.insert(link.name.as_str(), i).is_some() {
                return Err(unsupported(format!(
                    "link '{}' is defined twice",
                    link.name
                )));
            }
        }
        let mut parent: Vec<Option<usize>> = vec![None; robot.links.len()];
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
        let mut child_of = Vec::with_capacity(robot.joints.len());
        let mut parent_of = Vec::with_capacity(robot.joints.len());
        for (j, joint) in robot.joints.iter().enumerate() {
            let lookup = |name: &str| {
                index
                    .get(name)
                    .copied()
                    .ok_or_else(|| KinematicsError::MissingLink {
                        urdf: source.to_string(),
                        joint: joint.name.clone(),
                        link: name.to_string(),
                    })
            };
            let p = lookup(&joint.parent.link)?;
            let c = lookup(&joint.child.link)?;
            if let Some(other) = parent[c] {
                return Err(unsupported(format!(
                    "link '{}' is the child of two joints ('{}' and '{}'); the links must form a tree",
                    robot.links[c].name, robot.joints[other].name, joint.name
                )));
            }
            parent[c] = Some(j);
            children[p].push(j);
            child_of.push(c);
            parent_of.push(p);
        }
        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&l| parent[l].is_none())
            .collect();
        let root = match roots.as_slice() {
            [root] => *root,
            [] => return Err(unsupported("the links form a loop (no root link)".into())),
            many => {
                let names: Vec<&str> = many.iter().map(|&l| robot.links[l].name.as_str()).collect();
                return Err(unsupported(format!(
                    "{} links have no parent joint ({}); the chain must be connected",
                    many.len(),
                    names.join(", ")
                )));
            }
        };
        let tree = Self {
            robot,
            root,
            parent,
            children,
            child_of,
            parent_of,
        };
        let reached = tree.preorder(root).len();
        if reached != robot.links.len() {
            // With one root and one parent per link, the unreached links lie on a loop.
            let seen = tree.preorder(root);
            let stray = (0..robot.links.len())
                .find(|l| !seen.contains(l))
                .map_or("?", |l| robot.links[l].name.as_str());
            return Err(unsupported(format!(
                "the joints form a loop through link '{stray}'"
            )));
        }
        Ok(tree)
    }

    /// Links below and including `link`, depth first, children in file order.
    pub(crate) fn preorder(&self, link: usize) -> Vec<usize> {
        let mut out = Vec::new();
        let mut stack = vec![link];
        while let Some(l) = stack.pop() {
            out.push(l);
            if out.len() > self.robot.links.len() {
                break; // a loop; Tree::new reports it
            }
            for &j in self.children[l].iter().rev() {
                stack.push(self.child_of[j]);
            }
        }
        out
    }

    pub(crate) fn link_name(&self, link: usize) -> &str {
        &self.robot.links[link].name
    }

    pub(crate) fn joint(&self, j: usize) -> &urdf_rs::Joint {
        &self.robot.joints[j]
    }

    /// Joints from the root to `link`, root side first.
    pub(crate) fn path_to(&self, link: usize) -> Vec<usize> {
        let mut path = Vec::new();
        let mut l = link;
        while let Some(j) = self.parent[l] {
            path.push(j);
            l = self.parent_of[j];
            if path.len() > self.robot.joints.len() {
                break;
            }
        }
        path.reverse();
        path
    }

    /// The link index of `name`.
    pub(crate) fn find_link(&self, name: &str) -> Option<usize> {
        self.robot.links.iter().position(|l| l.name == name)
    }

    /// The default tip (see the module documentation).
    pub(crate) fn default_tip(&self) -> usize {
        // Depth-first in file order; the first link reaching a larger count of rotary joints
        // wins, which is the first such path in file order.
        let mut best = (0usize, self.root);
        let mut stack = vec![(self.root, 0usize)];
        while let Some((l, count)) = stack.pop() {
            if count > best.0 {
                best = (count, l);
            }
            for &j in self.children[l].iter().rev() {
                let add = match role(self.joint(j)) {
                    JointRole::Rotary => 1,
                    JointRole::Fixed => 0,
                    JointRole::Other => continue,
                };
                stack.push((self.child_of[j], count + add));
            }
        }
        let last_moving = best.1;
        // tool0 below it through fixed joints only.
        let mut fixed_below = Vec::new();
        let mut stack = vec![last_moving];
        while let Some(l) = stack.pop() {
            fixed_below.push(l);
            for &j in self.children[l].iter().rev() {
                if role(self.joint(j)) == JointRole::Fixed {
                    stack.push(self.child_of[j]);
                }
            }
        }
        if let Some(&tool0) = fixed_below.iter().find(|&&l| self.link_name(l) == "tool0") {
            return tool0;
        }
        let mut tip = last_moving;
        loop {
            let fixed: Vec<usize> = self.children[tip]
                .iter()
                .copied()
                .filter(|&j| role(self.joint(j)) == JointRole::Fixed)
                .collect();
            // Side bodies (a leaf link with geometry, e.g. Franka's self-collision capsules
            // `panda_link7_sc`) do not branch the run: a flange is a bare frame or leads on.
            let frames: Vec<usize> = fixed
                .iter()
                .copied()
                .filter(|&j| !self.is_side_body(self.child_of[j]))
                .collect();
            match (fixed.as_slice(), frames.as_slice()) {
                ([j], _) | (_, [j]) => tip = self.child_of[*j],
                _ => return tip,
            }
        }
    }

    /// Whether `link` is a leaf with collision or visual geometry (a body hung on its parent,
    /// not a frame the chain can end at).
    fn is_side_body(&self, link: usize) -> bool {
        let l = &self.robot.links[link];
        self.children[link].is_empty() && (!l.collision.is_empty() || !l.visual.is_empty())
    }
}
