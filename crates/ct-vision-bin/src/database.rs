//! The model database (paper §6): macro features of every face of every part, z-scored, and
//! Euclidean nearest-neighbour matching with a rejection threshold (eq. 4).
//!
//! **Training.** Each entry is one training view of one face: `(class, face, features)`, e.g.
//! `("square_prism", "top", …)` from an aligned surface of the part lying flat on the dark
//! table. Several views of the same face (other rotations and positions) are several entries;
//! their scatter is what the default rejection threshold is made from.
//!
//! **Normalisation.** Each feature is normalised to zero mean and unit variance over all
//! entries: `z = (f − μ)/σ` (population σ). Distances are Euclidean on `z` (eq. 4), in units
//! of the database's standard deviations.
//!
//! **Rejection.** A scene surface is in the database when its nearest entry is at most
//! `reject_distance` away. By default that is `max(reject_floor, reject_factor·s_w)`, where
//! `s_w` is the within-face scatter: the RMS distance of the entries to the mean of their own
//! `(class, face)`, i.e. how far the training views of one face already lie apart (0.035 for
//! synthetic views of the bin parts, so the floor decides). The floor, 0.75, stands for what
//! training views cannot show: on synthetic heaps (tilts up to 30°, 2 mm depth noise) the
//! recognised top faces matched within 0.14, while the unknown shapes tried (a 30 mm hexagon,
//! a 3 cm square, a 7 × 3 cm rectangle) lie 1.1 or more from every face and the closest two
//! distinct big faces (the cross's and the star's tops) 1.07 apart. Faces with 10–20 % hidden
//! lie 0.4–1.5 away: mostly refused, which is why only topmost surfaces are matched.
//!
//! **Ambiguity.** Faces of different parts can look alike: a 5 × 2 cm side of the square
//! prism is the same rectangle as a side of the triangle prism. A match reports the nearest
//! entry of *another* class and the margin between the two distances; it is ambiguous when the
//! margin is below `min_margin`, or when the matched face is *confusable*: its mean lies
//! within `confusable_distance` of the mean of a face of another class (listed by
//! [`ModelDatabase::confusable`]). A cell refuses ambiguous matches.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::features::MacroFeatures;
use crate::{BinVisionError, Result};

const F: usize = MacroFeatures::LEN;

/// Version of the database's JSON form.
pub const DATABASE_FORMAT: u32 = 1;

/// One training view of one face.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelEntry {
    /// The part (e.g. `"square_prism"`).
    pub class: String,
    /// Its face (e.g. `"top"`, `"side_long"`).
    pub face: String,
    /// The face's macro features in this view.
    pub features: MacroFeatures,
}

/// How a database is finalised.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DatabaseConfig {
    /// A fixed rejection distance (z units); `None`: the rule in the module doc.
    pub reject_distance: Option<f64>,
    /// Multiple of the within-face scatter.
    pub reject_factor: f64,
    /// Smallest rejection distance, z units.
    pub reject_floor: f64,
    /// Matches whose second-class distance exceeds the best by less are ambiguous, z units.
    pub min_margin: f64,
    /// Faces of different classes whose means are closer are confusable, z units.
    pub confusable_distance: f64,
}

impl Default for DatabaseConfig {
    fn default() -> Self {
        Self { reject_distance: None, reject_factor: 5.0, reject_floor: 0.75, min_margin: 0.25, confusable_distance: 0.5 }
    }
}

impl DatabaseConfig {
    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<()> {
        let check = |field: &'static str, v: f64, ok: bool, expected: &'static str| {
            if v.is_finite() && ok { Ok(()) } else { Err(BinVisionError::Config { field, value: v.to_string(), expected }) }
        };
        if let Some(d) = self.reject_distance {
            check("database.reject_distance", d, d > 0.0, "> 0")?;
        }
        check("database.reject_factor", self.reject_factor, self.reject_factor > 0.0, "> 0")?;
        check("database.reject_floor", self.reject_floor, self.reject_floor >= 0.0, ">= 0")?;
        check("database.min_margin", self.min_margin, self.min_margin >= 0.0, ">= 0")?;
        check("database.confusable_distance", self.confusable_distance, self.confusable_distance >= 0.0, ">= 0")?;
        Ok(())
    }
}

/// Collects training views; [`DatabaseBuilder::finalise`] makes the database.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DatabaseBuilder {
    entries: Vec<ModelEntry>,
}

impl DatabaseBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds one training view of face `face` of part `class`.
    pub fn add(&mut self, class: &str, face: &str, features: MacroFeatures) -> Result<()> {
        let entry = ModelEntry { class: class.to_string(), face: face.to_string(), features };
        check_entry(self.entries.len(), &entry)?;
        self.entries.push(entry);
        Ok(())
    }

    /// Entries added so far.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether nothing was added.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The database: statistics, rejection distance and confusable faces.
    pub fn finalise(self, config: &DatabaseConfig) -> Result<ModelDatabase> {
        config.validate()?;
        let derived = Derived::of(&self.entries)?;
        let reject_distance =
            config.reject_distance.unwrap_or((config.reject_factor * derived.within_face_spread).max(config.reject_floor));
        if !(reject_distance.is_finite() && reject_distance > 0.0) {
            return Err(BinVisionError::Config {
                field: "database.reject_floor",
                value: config.reject_floor.to_string(),
                expected: "> 0 when the training views of every face are identical",
            });
        }
        let confusable = confusable_pairs(&derived.faces, config.confusable_distance);
        Ok(ModelDatabase {
            format: DATABASE_FORMAT,
            entries: self.entries,
            mean: derived.mean,
            std: derived.std,
            within_face_spread: derived.within_face_spread,
            reject_distance,
            min_margin: config.min_margin,
            confusable_distance: config.confusable_distance,
            confusable,
            normalised: derived.normalised,
        })
    }
}

fn check_entry(index: usize, e: &ModelEntry) -> Result<()> {
    if e.class.trim().is_empty() || e.face.trim().is_empty() {
        return Err(BinVisionError::Model(format!("entry {index}: class and face names must not be empty")));
    }
    e.features.validate().map_err(|err| BinVisionError::Model(format!("entry {index} ({}/{}): {err}", e.class, e.face)))
}

/// Two faces of different classes that look alike.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfusablePair {
    /// First class and face.
    pub a: (String, String),
    /// Second class and face.
    pub b: (String, String),
    /// Distance between their mean features, z units.
    pub distance: f64,
}

/// What the database says about one surface.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Match {
    /// Class of the nearest entry.
    pub class: String,
    /// Its face.
    pub face: String,
    /// Index of the nearest entry.
    pub entry: usize,
    /// Its distance, z units (eq. 4).
    pub distance: f64,
    /// Class, face and distance of the nearest entry of another class (`None` with one class).
    pub second: Option<(String, String, f64)>,
    /// `second distance − distance` (`None` with one class).
    pub margin: Option<f64>,
    /// `distance ≤ reject_distance`.
    pub accepted: bool,
    /// The margin is below `min_margin`, or the face is confusable with another class's.
    pub ambiguous: bool,
}

impl Match {
    /// Accepted and not ambiguous: the cell may act on it.
    pub fn is_confident(&self) -> bool {
        self.accepted && !self.ambiguous
    }
}

/// The finalised database.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelDatabase {
    format: u32,
    entries: Vec<ModelEntry>,
    mean: [f64; F],
    std: [f64; F],
    within_face_spread: f64,
    reject_distance: f64,
    min_margin: f64,
    confusable_distance: f64,
    confusable: Vec<ConfusablePair>,
    #[serde(skip)]
    normalised: Vec<[f64; F]>,
}

impl ModelDatabase {
    /// The training entries.
    pub fn entries(&self) -> &[ModelEntry] {
        &self.entries
    }

    /// Feature means, [`MacroFeatures::NAMES`] order.
    pub fn mean(&self) -> [f64; F] {
        self.mean
    }

    /// Feature standard deviations.
    pub fn std(&self) -> [f64; F] {
        self.std
    }

    /// RMS distance of the entries to their face's mean, z units.
    pub fn within_face_spread(&self) -> f64 {
        self.within_face_spread
    }

    /// Matches farther than this are rejected, z units.
    pub fn reject_distance(&self) -> f64 {
        self.reject_distance
    }

    /// The ambiguity margin, z units.
    pub fn min_margin(&self) -> f64 {
        self.min_margin
    }

    /// Faces of different classes that look alike.
    pub fn confusable(&self) -> &[ConfusablePair] {
        &self.confusable
    }

    /// The classes, sorted.
    pub fn classes(&self) -> Vec<String> {
        let mut c: Vec<String> = self.entries.iter().map(|e| e.class.clone()).collect();
        c.sort();
        c.dedup();
        c
    }

    /// The same database with another rejection distance.
    pub fn with_reject_distance(mut self, distance: f64) -> Result<Self> {
        if !(distance.is_finite() && distance > 0.0) {
            return Err(BinVisionError::Config { field: "reject_distance", value: distance.to_string(), expected: "a finite number > 0" });
        }
        self.reject_distance = distance;
        Ok(self)
    }

    /// z-scored features.
    pub fn normalise(&self, f: &MacroFeatures) -> [f64; F] {
        let a = f.to_array();
        std::array::from_fn(|i| (a[i] - self.mean[i]) / self.std[i])
    }

    /// The nearest entry and the nearest entry of another class (eq. 4).
    pub fn match_features(&self, features: &MacroFeatures) -> Result<Match> {
        features.validate()?;
        let z = self.normalise(features);
        let dist = |n: &[f64; F]| n.iter().zip(&z).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
        let mut best: Option<(usize, f64)> = None;
        for (i, n) in self.normalised.iter().enumerate() {
            let d = dist(n);
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((i, d));
            }
        }
        let Some((bi, bd)) = best else {
            return Err(BinVisionError::Model("the database has no entries".into()));
        };
        let class = &self.entries[bi].class;
        let mut second: Option<(usize, f64)> = None;
        for (i, n) in self.normalised.iter().enumerate() {
            if &self.entries[i].class == class {
                continue;
            }
            let d = dist(n);
            if second.is_none_or(|(_, sd)| d < sd) {
                second = Some((i, d));
            }
        }
        let face = &self.entries[bi].face;
        let margin = second.map(|(_, sd)| sd - bd);
        let confusable = self.confusable.iter().any(|p| (&p.a.0 == class && &p.a.1 == face) || (&p.b.0 == class && &p.b.1 == face));
        Ok(Match {
            class: class.clone(),
            face: face.clone(),
            entry: bi,
            distance: bd,
            second: second.map(|(i, d)| (self.entries[i].class.clone(), self.entries[i].face.clone(), d)),
            margin,
            accepted: bd <= self.reject_distance,
            ambiguous: confusable || margin.is_some_and(|m| m < self.min_margin),
        })
    }

    /// Mean features of face `face` of `class`, if it is in the database.
    pub fn face_mean(&self, class: &str, face: &str) -> Option<MacroFeatures> {
        let group: Vec<&ModelEntry> = self.entries.iter().filter(|e| e.class == class && e.face == face).collect();
        if group.is_empty() {
            return None;
        }
        let mut m = [0.0; F];
        for e in &group {
            for (a, v) in m.iter_mut().zip(e.features.to_array()) {
                *a += v / group.len() as f64;
            }
        }
        Some(MacroFeatures { area_m2: m[0], perimeter_m: m[1], shape_factor: m[2], min_radius_m: m[3], max_radius_m: m[4] })
    }

    /// The database as JSON.
    pub fn to_json(&self) -> String {
        // Plain numbers and strings: serialising cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// A database from [`Self::to_json`] output, checked: the format version, every entry,
    /// and that the stored statistics and confusable faces are those of the entries.
    pub fn from_json(json: &str) -> Result<Self> {
        let db: Self = serde_json::from_str(json).map_err(|e| BinVisionError::Json { what: "model database", message: e.to_string() })?;
        db.validated()
    }

    /// Checks a deserialised database and rebuilds its normalised entries.
    pub(crate) fn validated(mut self) -> Result<Self> {
        if self.format != DATABASE_FORMAT {
            return Err(BinVisionError::Model(format!("model database format {} (this build reads {DATABASE_FORMAT})", self.format)));
        }
        let derived = Derived::of(&self.entries)?;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-300);
        for i in 0..F {
            if !close(self.mean[i], derived.mean[i]) || !close(self.std[i], derived.std[i]) {
                return Err(BinVisionError::Model(format!(
                    "model database: stored statistics of {} (mean {}, std {}) are not those of its entries (mean {}, std {})",
                    MacroFeatures::NAMES[i],
                    self.mean[i],
                    self.std[i],
                    derived.mean[i],
                    derived.std[i]
                )));
            }
        }
        if !close(self.within_face_spread, derived.within_face_spread) {
            return Err(BinVisionError::Model("model database: stored within-face spread is not that of its entries".into()));
        }
        let config = DatabaseConfig {
            reject_distance: Some(self.reject_distance),
            min_margin: self.min_margin,
            confusable_distance: self.confusable_distance,
            ..DatabaseConfig::default()
        };
        config.validate()?;
        let confusable = confusable_pairs(&derived.faces, self.confusable_distance);
        let same = confusable.len() == self.confusable.len()
            && confusable.iter().zip(&self.confusable).all(|(a, b)| a.a == b.a && a.b == b.b && close(a.distance, b.distance));
        if !same {
            return Err(BinVisionError::Model("model database: the list of confusable faces is not that of its entries".into()));
        }
        self.normalised = derived.normalised;
        Ok(self)
    }
}

/// Statistics of a set of entries.
struct Derived {
    mean: [f64; F],
    std: [f64; F],
    normalised: Vec<[f64; F]>,
    within_face_spread: f64,
    /// `(class, face) → mean z-scored features`, sorted by name.
    faces: BTreeMap<(String, String), [f64; F]>,
}

impl Derived {
    fn of(entries: &[ModelEntry]) -> Result<Self> {
        if entries.len() < 2 {
            return Err(BinVisionError::Model(format!("the database needs at least 2 entries, has {}", entries.len())));
        }
        for (i, e) in entries.iter().enumerate() {
            check_entry(i, e)?;
        }
        let n = entries.len() as f64;
        let mut mean = [0.0; F];
        for e in entries {
            for (m, v) in mean.iter_mut().zip(e.features.to_array()) {
                *m += v / n;
            }
        }
        let mut std = [0.0; F];
        for e in entries {
            for (i, v) in e.features.to_array().iter().enumerate() {
                std[i] += (v - mean[i]).powi(2) / n;
            }
        }
        for (i, s) in std.iter_mut().enumerate() {
            *s = s.sqrt();
            if s.is_nan() || *s <= 1e-9 * mean[i].abs() {
                return Err(BinVisionError::Model(format!(
                    "feature {} has no spread over the database (all {})",
                    MacroFeatures::NAMES[i],
                    mean[i]
                )));
            }
        }
        let normalised: Vec<[f64; F]> = entries
            .iter()
            .map(|e| {
                let a = e.features.to_array();
                std::array::from_fn(|i| (a[i] - mean[i]) / std[i])
            })
            .collect();
        let mut sums: BTreeMap<(String, String), ([f64; F], usize)> = BTreeMap::new();
        for (e, z) in entries.iter().zip(&normalised) {
            let slot = sums.entry((e.class.clone(), e.face.clone())).or_insert(([0.0; F], 0));
            for (a, v) in slot.0.iter_mut().zip(z) {
                *a += v;
            }
            slot.1 += 1;
        }
        let faces: BTreeMap<(String, String), [f64; F]> = sums.into_iter().map(|(k, (s, c))| (k, s.map(|v| v / c as f64))).collect();
        let mut ss = 0.0;
        for (e, z) in entries.iter().zip(&normalised) {
            let m = &faces[&(e.class.clone(), e.face.clone())];
            ss += z.iter().zip(m).map(|(a, b)| (a - b) * (a - b)).sum::<f64>();
        }
        Ok(Self { mean, std, normalised, within_face_spread: (ss / n).sqrt(), faces })
    }
}

fn confusable_pairs(faces: &BTreeMap<(String, String), [f64; F]>, limit: f64) -> Vec<ConfusablePair> {
    let list: Vec<(&(String, String), &[f64; F])> = faces.iter().collect();
    let mut out = Vec::new();
    for (i, (ka, ma)) in list.iter().enumerate() {
        for (kb, mb) in &list[i + 1..] {
            if ka.0 == kb.0 {
                continue;
            }
            let d = ma.iter().zip(mb.iter()).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
            if d < limit {
                out.push(ConfusablePair { a: (*ka).clone(), b: (*kb).clone(), distance: d });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests;
