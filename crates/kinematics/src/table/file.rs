//! The table file: a magic line, a RON header saying what the table was built for, a
//! separator, and a little-endian body of fixed-width words (run starts, then runs), hashed
//! with XXH3-64; written atomically, loaded with every identity check.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::settings::{TableRegion, TableSettings, ToolSpec};
use super::{REFERENCE_AXIS_RULE, Table, unpack};
use crate::chain::fnv1a;
use crate::error::{KinematicsError, Result};
use crate::robot::Robot;

/// Table file format version; bump when the layout or the meaning of the entries changes.
/// Version 2: three-valued entries over the robot's whole reach in cylindrical cells.
/// Version 3: the same entries, the body hashed with XXH3-64 (was a word-wise FNV-1a).
pub const TABLE_FORMAT_VERSION: u32 = 3;

const MAGIC: &[u8] = b"HANDEY-ORIENTATION-RANGE-TABLE\n";
const BODY_SEPARATOR: &[u8] = b"\n%%BODY%%\n";

/// The RON header of a table file: what it was built for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TableHeader {
    /// [`TABLE_FORMAT_VERSION`] when written.
    pub format_version: u32,
    /// The robot's name.
    pub robot_name: String,
    /// [`Robot::fingerprint`] in hex.
    pub robot_fingerprint: String,
    /// The gripper's name.
    pub gripper_name: String,
    /// The gripper's fingerprint.
    pub gripper_fingerprint: String,
    /// The tool rotation flange ← gripper (column-major 3 × 3).
    pub tool_rotation: [f64; 9],
    /// The tool translation flange ← gripper, metres.
    pub tool_translation: [f64; 3],
    /// The sampling settings.
    pub settings: TableSettings,
    /// The region covered (derived from the robot and the tool).
    pub region: TableRegion,
    /// The covering-radius estimate of the normals, radians.
    pub normal_covering: f64,
    /// The neighbourhood radius of every entry's normal, radians.
    pub normal_radius: f64,
    /// The reference-axis rule of the normals (informative).
    pub reference_axis_rule: String,
    /// Entries (cell × normal × θ bin × branch) sure, never and unsure (informative).
    pub counts: [u64; 3],
    /// Hash of version, robot, gripper, tool, settings and region.
    pub hash: String,
    /// Hash of the body bytes (detects truncation or corruption).
    pub body_hash: String,
}

/// The header hash of a table for this robot, tool and settings.
pub(super) fn identity_hash(
    robot: &Robot,
    tool: &ToolSpec,
    settings: &TableSettings,
) -> Result<String> {
    let t = tool.pose_flange_gripper;
    let region = TableRegion::of(robot, &t)?;
    let text = format!(
        "v{TABLE_FORMAT_VERSION}|{:016x}|{}|{:?}|{:?}|{:?}|{:?}|{REFERENCE_AXIS_RULE}",
        robot.fingerprint(),
        tool.fingerprint,
        t.matrix3.to_cols_array(),
        t.translation.to_array(),
        settings,
        region
    );
    Ok(format!("{:016x}", fnv1a(text.as_bytes())))
}

/// The body hash: XXH3-64 (detects truncation and corruption; 1 MB in about 0.05 ms).
fn body_hash(bytes: &[u8]) -> u64 {
    xxhash_rust::xxh3::xxh3_64(bytes)
}

/// The file name under `dir` of the default table for this robot, tool and settings (the
/// identity hash is part of the name, so a changed robot or gripper gets a new file).
pub fn default_table_path(
    dir: &Path,
    robot: &Robot,
    tool: &ToolSpec,
    settings: &TableSettings,
) -> PathBuf {
    let safe = |s: &str| -> String {
        s.chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    };
    // Names are bounded (a 300-character robot name made the file name too long for the
    // file system): a long one keeps its first 40 characters and gets its hash.
    let bounded = |s: &str| -> String {
        let s = safe(s);
        if s.len() <= 48 {
            s
        } else {
            let head: String = s.chars().take(40).collect();
            format!("{head}-{:08x}", body_hash(s.as_bytes()) as u32)
        }
    };
    dir.join(format!(
        "{}-{}-v{TABLE_FORMAT_VERSION}-{}.table",
        bounded(robot.name()),
        bounded(&tool.name),
        // An arm without a table (no spherical wrist) still gets a name: building or loading
        // a table there is refused.
        identity_hash(robot, tool, settings)
            .unwrap_or_else(|_| format!("{:016x}", robot.fingerprint()))
    ))
}

/// The command that rebuilds a table.
pub fn rebuild_command(
    robot: &Robot,
    tool: &ToolSpec,
    settings: &TableSettings,
    out: &Path,
) -> String {
    format!(
        "handey tables --robot {} --gripper {} --out {} {}",
        robot.chain().source(),
        tool.source,
        out.display(),
        settings.cli_options()
    )
}

impl Table {
    /// Writes the table atomically: to a temporary file in the same directory, then renamed.
    /// An interrupted write leaves at most a stray `.*.tmp` file, never a partial table.
    ///
    /// # Errors
    /// [`KinematicsError::Io`], [`KinematicsError::TableEncode`].
    pub fn save(&self, path: &Path) -> Result<()> {
        let mut body = Vec::with_capacity(8 + 4 * (self.starts.len() + self.runs.len()));
        body.extend_from_slice(&(self.starts.len() as u32).to_le_bytes());
        body.extend_from_slice(&(self.runs.len() as u32).to_le_bytes());
        for v in self.starts.iter().chain(&self.runs) {
            body.extend_from_slice(&v.to_le_bytes());
        }
        let mut header = self.header.clone();
        header.body_hash = format!("{:016x}", body_hash(&body));
        let header_text = ron::ser::to_string_pretty(&header, ron::ser::PrettyConfig::default())
            .map_err(|e| KinematicsError::TableEncode {
                path: path.to_path_buf(),
                message: format!("header: {e}"),
            })?;
        let io = |action: &'static str, p: &Path| {
            let p = p.to_path_buf();
            move |source| KinematicsError::Io {
                path: p,
                action,
                source,
            }
        };
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir).map_err(io("create directory", dir))?;
        let file_name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "table".into());
        let tmp = dir.join(format!(".{file_name}.{}.tmp", std::process::id()));
        let result = (|| {
            let mut f = std::fs::File::create(&tmp).map_err(io("create", &tmp))?;
            f.write_all(MAGIC).map_err(io("write", &tmp))?;
            f.write_all(header_text.as_bytes())
                .map_err(io("write", &tmp))?;
            f.write_all(BODY_SEPARATOR).map_err(io("write", &tmp))?;
            f.write_all(&body).map_err(io("write", &tmp))?;
            f.sync_all().map_err(io("sync", &tmp))?;
            std::fs::rename(&tmp, path).map_err(io("rename into place", path))
        })();
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        result
    }

    /// Loads a table, refusing one built for another robot, gripper, tool transform, region,
    /// settings or format version (the message says what differs and how to rebuild).
    /// `expected_settings` may be `None` to accept any settings.
    ///
    /// # Errors
    /// [`KinematicsError::Io`], [`KinematicsError::TableCorrupt`],
    /// [`KinematicsError::TableMismatch`].
    pub fn load(
        path: &Path,
        robot: &Robot,
        tool: &ToolSpec,
        expected_settings: Option<&TableSettings>,
    ) -> Result<Self> {
        let bytes = crate::read::read_capped(path, crate::read::MAX_TABLE_FILE_BYTES, "table file")
            .map_err(|source| KinematicsError::Io {
                path: path.to_path_buf(),
                action: "read",
                source,
            })?;
        let settings_for_cmd = |h: Option<&TableHeader>| {
            expected_settings
                .cloned()
                .or_else(|| h.map(|h| h.settings.clone()))
                .unwrap_or_default()
        };
        let corrupt = |message: String, h: Option<&TableHeader>| KinematicsError::TableCorrupt {
            path: path.to_path_buf(),
            message,
            rebuild: rebuild_command(robot, tool, &settings_for_cmd(h), path),
        };
        let rest = bytes
            .strip_prefix(MAGIC)
            .ok_or_else(|| corrupt("not a handey table file (bad magic line)".into(), None))?;
        let sep = rest
            .windows(BODY_SEPARATOR.len())
            .position(|w| w == BODY_SEPARATOR)
            .ok_or_else(|| corrupt("no body separator".into(), None))?;
        let header_text = std::str::from_utf8(&rest[..sep])
            .map_err(|e| corrupt(format!("header is not UTF-8: {e}"), None))?;
        let body = &rest[sep + BODY_SEPARATOR.len()..];
        let mismatch = |found: String, expected: String, h: Option<&TableHeader>| {
            KinematicsError::TableMismatch {
                path: path.to_path_buf(),
                found,
                expected,
                rebuild: rebuild_command(robot, tool, &settings_for_cmd(h), path),
            }
        };
        // The version first, from the header's text, so that an older layout is named as
        // such rather than as unreadable.
        let version = header_text.split("format_version:").nth(1).and_then(|t| {
            t.trim_start()
                .split(|c: char| !c.is_ascii_digit())
                .next()
                .and_then(|d| d.parse::<u32>().ok())
        });
        if let Some(v) = version
            && v != TABLE_FORMAT_VERSION
        {
            return Err(mismatch(
                format!("table format version {v}"),
                format!(
                    "version {TABLE_FORMAT_VERSION} (three-valued entries over the robot's whole reach, XXH3 body hash)"
                ),
                None,
            ));
        }
        let header: TableHeader =
            ron::from_str(header_text).map_err(|e| corrupt(format!("header: {e}"), None))?;
        let h = Some(&header);
        let robot_fp = format!("{:016x}", robot.fingerprint());
        if header.robot_fingerprint != robot_fp {
            return Err(mismatch(
                format!(
                    "robot '{}' ({})",
                    header.robot_name, header.robot_fingerprint
                ),
                format!(
                    "robot '{}' ({robot_fp}) from {}",
                    robot.name(),
                    robot.chain().source()
                ),
                h,
            ));
        }
        if header.gripper_fingerprint != tool.fingerprint {
            return Err(mismatch(
                format!(
                    "gripper '{}' ({})",
                    header.gripper_name, header.gripper_fingerprint
                ),
                format!(
                    "gripper '{}' ({}) from {}",
                    tool.name, tool.fingerprint, tool.source
                ),
                h,
            ));
        }
        let t = tool.pose_flange_gripper;
        if header.tool_rotation != t.matrix3.to_cols_array()
            || header.tool_translation != t.translation.to_array()
        {
            return Err(mismatch(
                format!(
                    "tool transform {:?} / {:?}",
                    header.tool_rotation, header.tool_translation
                ),
                format!(
                    "tool transform {:?} / {:?}",
                    t.matrix3.to_cols_array(),
                    t.translation.to_array()
                ),
                h,
            ));
        }
        let region = TableRegion::of(robot, &t)?;
        if header.region != region {
            return Err(mismatch(
                format!(
                    "region r ≤ {:.4} m, z ∈ [{:.4}, {:.4}] m",
                    header.region.r_max, header.region.z_min, header.region.z_max
                ),
                format!(
                    "the reach of this robot and tool, r ≤ {:.4} m, z ∈ [{:.4}, {:.4}] m",
                    region.r_max, region.z_min, region.z_max
                ),
                h,
            ));
        }
        if let Some(s) = expected_settings
            && &header.settings != s
        {
            return Err(mismatch(
                format!("settings {:?}", header.settings),
                format!("settings {s:?}"),
                h,
            ));
        }
        let expected_hash = identity_hash(robot, tool, &header.settings)?;
        if header.hash != expected_hash {
            return Err(mismatch(
                format!("identity hash {}", header.hash),
                format!("identity hash {expected_hash}"),
                h,
            ));
        }
        if header.body_hash != format!("{:016x}", body_hash(body)) {
            return Err(corrupt(
                "body hash mismatch (truncated or modified file)".into(),
                h,
            ));
        }
        header
            .settings
            .validate(&header.region)
            .map_err(|e| corrupt(format!("settings: {e}"), h))?;
        let word = |i: usize| -> Option<u32> {
            let b = body.get(4 * i..4 * i + 4)?;
            let mut w = [0u8; 4];
            w.copy_from_slice(b);
            Some(u32::from_le_bytes(w))
        };
        let layout = || corrupt("body does not match the header's layout".into(), h);
        let (n_starts, n_runs) = match (word(0), word(1)) {
            (Some(a), Some(b)) => (a as usize, b as usize),
            _ => return Err(layout()),
        };
        let dims = header.settings.dims(&header.region);
        let k_count = header.settings.normals as usize;
        let entries = dims[0] * dims[1] * k_count;
        if n_starts != entries + 1 || body.len() != 4 * (2 + n_starts + n_runs) {
            return Err(layout());
        }
        let mut words = body[8..]
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]));
        let starts: Vec<u32> = words.by_ref().take(n_starts).collect();
        let runs: Vec<u32> = words.collect();
        let bins = header.settings.theta_bins;
        let consistent = starts.first() == Some(&0)
            && starts.windows(2).all(|w| w[0] <= w[1])
            && starts.last().map(|&l| l as usize) == Some(runs.len())
            && starts.windows(2).all(|w| {
                runs.get(w[0] as usize..w[1] as usize)
                    .is_some_and(|rs| rs.iter().map(|&v| unpack(v).1).sum::<u32>() == bins)
            });
        if !consistent {
            return Err(layout());
        }
        Ok(Self::assemble(header, starts, runs))
    }

    /// Loads the table at `path`, or builds and saves it when it is missing, corrupt or was
    /// built for something else (meant for the default path from [`default_table_path`],
    /// whose name already encodes robot, gripper and settings).
    ///
    /// # Errors
    /// [`KinematicsError::Io`] (other than a missing file), [`KinematicsError::BadSettings`].
    pub fn load_or_build(
        path: &Path,
        robot: &Robot,
        tool: &ToolSpec,
        settings: &TableSettings,
        progress: impl Fn(u64) + Sync,
    ) -> Result<Self> {
        match Self::load(path, robot, tool, Some(settings)) {
            Ok(table) => return Ok(table),
            Err(KinematicsError::Io { source, .. })
                if source.kind() != std::io::ErrorKind::NotFound =>
            {
                return Err(KinematicsError::Io {
                    path: path.to_path_buf(),
                    action: "read",
                    source,
                });
            }
            Err(_) => {}
        }
        let table = Self::build(robot, tool, settings, progress)?;
        table.save(path)?;
        Ok(table)
    }
}
