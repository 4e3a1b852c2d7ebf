//! A subject's marker template: the names, a reference pose, the segments and the pair distances.
//!
//! Stored as TOML (`swarmlabel calibrate` writes it). Unknown keys are rejected so that a typo in a
//! hand-edited template is an error, not a silently ignored setting; [`Template::load`] also checks that
//! names are unique, that segments and distances name known markers and that `up` is a unit vector, and its
//! errors name the file and the key (`segments[2].markers[0]`).
//!
//! ```toml
//! format = 1                      # file format version
//! name = "HC002D"                 # free text
//! up = [0.0, 0.0, 1.0]            # unit vector against gravity, lab frame (detected, never assumed)
//!
//! [[markers]]                     # in the order the labeller writes them
//! name = "LASI"                   # no subject prefix
//! position = [300.4, 256.1, 789.2] # reference pose, millimetres, lab frame
//!
//! [[segments]]                    # markers that move (nearly) rigidly together
//! name = "seg05_SACR"
//! markers = ["SACR", "RASI", "LASI"]
//!
//! [[distances]]                   # pair distance statistics over the calibration frames
//! a = "LASI"
//! b = "RASI"
//! mean_mm = 231.4
//! sd_mm = 0.8
//! min_mm = 229.6
//! max_mm = 233.0
//! ```

use serde::{Deserialize, Serialize};

/// Current version of the template file format.
pub const TEMPLATE_FORMAT: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Template {
    /// File format version, [`TEMPLATE_FORMAT`].
    pub format: u32,
    /// Free text: subject or marker-set name.
    pub name: String,
    /// Unit vector of the vertical (against gravity) in the lab frame of `markers[].position`.
    pub up: [f64; 3],
    /// The markers, in the order the labeller writes them.
    pub markers: Vec<TemplateMarker>,
    /// Groups of markers that move (nearly) rigidly together.
    #[serde(default)]
    pub segments: Vec<Segment>,
    /// Distance statistics of marker pairs (at least the pairs within each segment).
    #[serde(default)]
    pub distances: Vec<PairDistance>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TemplateMarker {
    /// Marker name without any subject prefix (`LASI`, not `Derrick:LASI`).
    pub name: String,
    /// Position in the reference pose, millimetres, lab frame of the calibration trial.
    pub position: [f64; 3],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    pub name: String,
    /// Names of the markers of this segment (each a name of `Template::markers`).
    pub markers: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PairDistance {
    pub a: String,
    pub b: String,
    /// Mean distance over the calibration frames where both are present, millimetres.
    pub mean_mm: f64,
    /// Standard deviation of that distance, millimetres.
    pub sd_mm: f64,
    pub min_mm: f64,
    pub max_mm: f64,
}

impl Template {
    pub fn marker_names(&self) -> impl Iterator<Item = &str> {
        self.markers.iter().map(|m| m.name.as_str())
    }

    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.markers.iter().position(|m| m.name == name)
    }
}

/// Errors reading, writing or checking a template. Each says which file and which key.
#[derive(Debug, thiserror::Error)]
pub enum TemplateError {
    #[error("reading template {path}: {cause}")]
    Read {
        path: std::path::PathBuf,
        cause: std::io::Error,
    },
    /// Not text: most often a trial given where a template belongs.
    #[error(
        "template {path} is not a text (TOML) file; a template is made from a labelled trial with `swarmlabel calibrate TRIAL -o subject.toml`"
    )]
    NotText { path: std::path::PathBuf },
    /// A text trial (TRC, CSV, TSV) given where a template belongs: it is not TOML.
    #[error(
        "template {path} is a trial, not a template; make a template from it with `swarmlabel calibrate {path} -o subject.toml`"
    )]
    Trial { path: std::path::PathBuf },
    #[error("writing template {path}: {cause}")]
    Write {
        path: std::path::PathBuf,
        cause: std::io::Error,
    },
    #[error("{path} already exists (use --force to overwrite)")]
    Exists { path: std::path::PathBuf },
    /// TOML syntax or a wrong/unknown key; `message` is the TOML parser's, which names the key and line.
    #[error("template {}: {message}", origin_name(origin))]
    Parse {
        origin: Option<std::path::PathBuf>,
        message: String,
    },
    #[error("template {}: key `{key}`: {message}", origin_name(origin))]
    Invalid {
        origin: Option<std::path::PathBuf>,
        key: String,
        message: String,
    },
    #[error("serialising template: {0}")]
    Serialise(String),
}

/// The TOML parser's message with its place as `line L, column C`, on one line: its own rendering draws the
/// offending line under the message, which does not fit a one-line error.
fn one_line_toml_error(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("line {line}, column {column}: {message}")
        }
        None => message,
    }
}

fn origin_name(origin: &Option<std::path::PathBuf>) -> String {
    origin
        .as_ref()
        .map_or_else(|| "(text)".to_string(), |p| p.display().to_string())
}

impl Template {
    /// Parses a template from TOML text and checks it ([`Template::validate`]).
    ///
    /// ```
    /// let text = swarmlabel_label::template::Template::paper14().to_toml_string().unwrap();
    /// let t = swarmlabel_label::template::Template::from_toml_str(&text).unwrap();
    /// assert_eq!(t.markers.len(), 14);
    /// ```
    pub fn from_toml_str(text: &str) -> Result<Template, TemplateError> {
        Self::parse(text, None)
    }

    fn parse(text: &str, origin: Option<&std::path::Path>) -> Result<Template, TemplateError> {
        let origin = origin.map(std::path::Path::to_path_buf);
        let t: Template = toml::from_str(text).map_err(|e| TemplateError::Parse {
            origin: origin.clone(),
            message: one_line_toml_error(text, &e),
        })?;
        t.validate()
            .map_err(|(key, message)| TemplateError::Invalid {
                origin,
                key,
                message,
            })?;
        Ok(t)
    }

    /// Reads and checks a template file.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Template, TemplateError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| {
            if source.kind() == std::io::ErrorKind::InvalidData {
                TemplateError::NotText {
                    path: path.to_path_buf(),
                }
            } else {
                TemplateError::Read {
                    path: path.to_path_buf(),
                    cause: source,
                }
            }
        })?;
        Self::parse(&text, Some(path)).map_err(|e| {
            let trial = path.extension().and_then(|x| x.to_str()).is_some_and(|x| {
                ["trc", "csv", "tsv"]
                    .iter()
                    .any(|t| x.eq_ignore_ascii_case(t))
            });
            match e {
                TemplateError::Parse { .. } if trial => TemplateError::Trial {
                    path: path.to_path_buf(),
                },
                e => e,
            }
        })
    }

    /// The template as TOML text.
    pub fn to_toml_string(&self) -> Result<String, TemplateError> {
        let body = toml::to_string(self).map_err(|e| TemplateError::Serialise(e.to_string()))?;
        Ok(format!(
            "# swarmlabel marker template (format {}). Positions in millimetres, lab frame; `up` is the vertical.\n{body}",
            self.format
        ))
    }

    /// Writes the template to `path`, refusing to overwrite an existing file unless `force`.
    ///
    /// The text goes to a temporary file beside the target first and is renamed over it, so a crash never
    /// leaves half a template.
    pub fn save(
        &self,
        path: impl AsRef<std::path::Path>,
        force: bool,
    ) -> Result<(), TemplateError> {
        let path = path.as_ref();
        if !force && path.exists() {
            return Err(TemplateError::Exists {
                path: path.to_path_buf(),
            });
        }
        let text = self.to_toml_string()?;
        let file_name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = path.with_file_name(format!(".{file_name}.tmp{}", std::process::id()));
        let write = |p: &std::path::Path| std::fs::write(p, text.as_bytes());
        write(&tmp)
            .and_then(|()| std::fs::rename(&tmp, path))
            .map_err(|source| {
                let _ = std::fs::remove_file(&tmp);
                TemplateError::Write {
                    path: path.to_path_buf(),
                    cause: source,
                }
            })
    }

    /// Checks what serde cannot: names unique and non-empty, segments and distances naming known markers,
    /// finite positions, a unit `up`. Returns the offending key and what is wrong with it.
    pub fn validate(&self) -> Result<(), (String, String)> {
        if self.format != TEMPLATE_FORMAT {
            return Err((
                "format".into(),
                format!(
                    "format {} is not supported (this swarmlabel reads format {TEMPLATE_FORMAT})",
                    self.format
                ),
            ));
        }
        let norm = self.up.iter().map(|c| c * c).sum::<f64>().sqrt();
        if !norm.is_finite() || (norm - 1.0).abs() > 1e-3 {
            return Err((
                "up".into(),
                format!("must be a unit vector, has length {norm}"),
            ));
        }
        let mut seen = std::collections::HashSet::new();
        for (i, m) in self.markers.iter().enumerate() {
            if m.name.trim().is_empty() {
                return Err((format!("markers[{i}].name"), "is empty".into()));
            }
            if !seen.insert(m.name.as_str()) {
                return Err((
                    format!("markers[{i}].name"),
                    format!("`{}` appears twice", m.name),
                ));
            }
            if m.position.iter().any(|c| !c.is_finite()) {
                return Err((
                    format!("markers[{i}].position"),
                    format!("`{}` has a non-finite coordinate", m.name),
                ));
            }
        }
        for (i, s) in self.segments.iter().enumerate() {
            for (j, n) in s.markers.iter().enumerate() {
                if !seen.contains(n.as_str()) {
                    return Err((
                        format!("segments[{i}].markers[{j}]"),
                        format!("`{n}` is not a marker of the template"),
                    ));
                }
            }
        }
        for (i, d) in self.distances.iter().enumerate() {
            for (key, n) in [("a", &d.a), ("b", &d.b)] {
                if !seen.contains(n.as_str()) {
                    return Err((
                        format!("distances[{i}].{key}"),
                        format!("`{n}` is not a marker of the template"),
                    ));
                }
            }
            if !(d.mean_mm.is_finite() && d.sd_mm.is_finite() && d.sd_mm >= 0.0) {
                return Err((
                    format!("distances[{i}]"),
                    format!("{}–{}: mean and sd must be finite, sd ≥ 0", d.a, d.b),
                ));
            }
        }
        Ok(())
    }

    /// The reference pose as points, in marker order.
    pub fn points(&self) -> Vec<nalgebra::Point3<f64>> {
        self.markers
            .iter()
            .map(|m| nalgebra::Point3::from(m.position))
            .collect()
    }

    /// The `up` vector as a nalgebra unit vector.
    pub fn up_vector(&self) -> nalgebra::Unit<nalgebra::Vector3<f64>> {
        nalgebra::Unit::new_normalize(nalgebra::Vector3::from(self.up))
    }

    /// The statistics of the pair `a`–`b` (in either order), if the template has them.
    pub fn distance(&self, a: &str, b: &str) -> Option<&PairDistance> {
        self.distances
            .iter()
            .find(|d| (d.a == a && d.b == b) || (d.a == b && d.b == a))
    }

    /// The segment a marker belongs to (the first one that lists it).
    pub fn segment_of(&self, name: &str) -> Option<&Segment> {
        self.segments
            .iter()
            .find(|s| s.markers.iter().any(|m| m == name))
    }

    /// The paper's 14-marker full-body set (Fang, He & Tolston 2010, appendix table 1), in a standing pose.
    ///
    /// The pose is a plausible adult (about 1.75 m) standing upright, facing +X, left side towards +Y, Z up,
    /// feet on the floor (z = 0); it is made up for this project, not measured. Segments group the markers that
    /// sit on one body part; pair distances are all pairs of that pose, with a made-up spread (3 mm within a
    /// segment, 15 % of the distance across joints) since a built-in set has no trial to measure it from.
    pub fn paper14() -> Template {
        // (name, x forward, y left, z up) in millimetres.
        const POSE: [(&str, f64, f64, f64); 14] = [
            ("CBHD", -90.0, 0.0, 1660.0),
            ("LSHO", -10.0, 185.0, 1440.0),
            ("RSHO", -10.0, -185.0, 1440.0),
            ("LELB", -40.0, 230.0, 1120.0),
            ("RELB", -40.0, -230.0, 1120.0),
            ("LWA", 10.0, 245.0, 860.0),
            ("RWA", 10.0, -245.0, 860.0),
            ("CLAD", 80.0, 0.0, 1400.0),
            ("LTHI", 60.0, 135.0, 690.0),
            ("RTHI", 60.0, -135.0, 690.0),
            ("LSHN", 80.0, 110.0, 400.0),
            ("RSHN", 80.0, -110.0, 400.0),
            ("LANK", -20.0, 105.0, 80.0),
            ("RANK", -20.0, -105.0, 80.0),
        ];
        const SEGMENTS: [(&str, &[&str]); 8] = [
            ("head", &["CBHD"]),
            ("trunk", &["LSHO", "RSHO", "CLAD"]),
            ("left_arm", &["LELB", "LWA"]),
            ("right_arm", &["RELB", "RWA"]),
            ("left_thigh", &["LTHI"]),
            ("right_thigh", &["RTHI"]),
            ("left_shank", &["LSHN", "LANK"]),
            ("right_shank", &["RSHN", "RANK"]),
        ];
        let markers: Vec<TemplateMarker> = POSE
            .iter()
            .map(|&(name, x, y, z)| TemplateMarker {
                name: name.to_string(),
                position: [x, y, z],
            })
            .collect();
        let segments: Vec<Segment> = SEGMENTS
            .iter()
            .map(|(name, m)| Segment {
                name: name.to_string(),
                markers: m.iter().map(|s| s.to_string()).collect(),
            })
            .collect();
        let same_segment = |a: &str, b: &str| {
            segments
                .iter()
                .any(|s| s.markers.iter().any(|m| m == a) && s.markers.iter().any(|m| m == b))
        };
        let mut distances = Vec::new();
        for i in 0..markers.len() {
            for j in i + 1..markers.len() {
                let (a, b) = (&markers[i], &markers[j]);
                let mean = (nalgebra::Point3::from(a.position)
                    - nalgebra::Point3::from(b.position))
                .norm();
                let sd = if same_segment(&a.name, &b.name) {
                    3.0
                } else {
                    0.15 * mean
                };
                distances.push(PairDistance {
                    a: a.name.clone(),
                    b: b.name.clone(),
                    mean_mm: mean,
                    sd_mm: sd,
                    min_mm: (mean - 3.0 * sd).max(0.0),
                    max_mm: mean + 3.0 * sd,
                });
            }
        }
        Template {
            format: TEMPLATE_FORMAT,
            name: "paper14".into(),
            up: [0.0, 0.0, 1.0],
            markers,
            segments,
            distances,
        }
    }

    /// A built-in marker set by name: `paper14` (alias `paper`).
    pub fn builtin(name: &str) -> Option<Template> {
        match name {
            "paper14" | "paper" => Some(Self::paper14()),
            _ => None,
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn toml_round_trip_keeps_every_field() {
        let t = Template::paper14();
        let text = t.to_toml_string().unwrap();
        assert_eq!(Template::from_toml_str(&text).unwrap(), t);
    }

    #[test]
    fn unknown_key_is_an_error_naming_the_key() {
        let text = Template::paper14().to_toml_string().unwrap().replacen(
            "name = \"paper14\"",
            "name = \"x\"\nnmae = 1",
            1,
        );
        let err = Template::from_toml_str(&text).unwrap_err().to_string();
        assert!(err.contains("nmae"), "{err}");
    }

    #[test]
    fn segment_with_unknown_marker_names_the_key() {
        let mut t = Template::paper14();
        t.segments[0].markers.push("LFHD".into());
        let text = t.to_toml_string().unwrap();
        let err = Template::from_toml_str(&text).unwrap_err().to_string();
        assert!(
            err.contains("segments[0].markers[1]") && err.contains("LFHD"),
            "{err}"
        );
    }

    #[test]
    fn load_error_says_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("subject.toml");
        std::fs::write(
            &path,
            "format = 1\nname = \"s\"\nup = [0.0, 0.0, 2.0]\nmarkers = []\n",
        )
        .unwrap();
        let err = Template::load(&path).unwrap_err().to_string();
        assert!(
            err.contains("subject.toml") && err.contains("`up`"),
            "{err}"
        );
    }

    #[test]
    fn a_trc_trial_given_as_the_template_says_to_calibrate_it() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("static.trc");
        std::fs::write(
            &path,
            "PathFileType\t4\t(X/Y/Z)\tstatic.trc\nDataRate\tCameraRate\n",
        )
        .unwrap();
        let err = Template::load(&path).unwrap_err();
        assert!(matches!(err, TemplateError::Trial { .. }), "{err}");
        assert!(err.to_string().contains("swarmlabel calibrate"), "{err}");
        // A template with a syntax error keeps the parser's message, with its line.
        let toml = dir.path().join("subject.toml");
        std::fs::write(&toml, "format 1\n").unwrap();
        let err = Template::load(&toml).unwrap_err().to_string();
        assert!(err.contains("line 1"), "{err}");
    }

    #[test]
    fn save_refuses_to_overwrite_without_force() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.toml");
        let t = Template::paper14();
        t.save(&path, false).unwrap();
        assert!(matches!(
            t.save(&path, false),
            Err(TemplateError::Exists { .. })
        ));
        t.save(&path, true).unwrap();
        assert_eq!(Template::load(&path).unwrap(), t);
    }

    #[test]
    fn paper14_is_standing_upright_with_head_highest() {
        let t = Template::paper14();
        let z = |n: &str| t.markers[t.index_of(n).unwrap()].position[2];
        assert!(z("CBHD") > z("LSHO") && z("LSHO") > z("LTHI") && z("LTHI") > z("LANK"));
        assert_eq!(t.segment_of("LWA").unwrap().name, "left_arm");
    }
}
