//! The `entries` table of a database: one row per entry — its features, its wingbeat's 27
//! parameters, the six terms and E as optimized and as verified, their gap, the evaluations, the
//! seed and where its optimization started.

use rusqlite::types::Value;

use super::DbError;
use super::features::{Feature, Features, N_FEATURES};
use crate::store::{ColumnType, Store, Table};
use crate::synth::verify::Verification;
use crate::synth::{BeatResult, BeatStart, Verdict};
use crate::wingbeat::{N_PARAMS, WingbeatParams};

/// The entries table.
pub const TABLE: &str = "entries";

/// Term names of the six unweighted terms, in [`crate::objective::ObjectiveTerms::as_array`]
/// order.
const TERMS: [&str; 6] = ["p", "v", "q", "omega", "u", "b"];

/// One entry as stored.
#[derive(Clone, Debug, PartialEq)]
pub struct EntryRow {
    pub idx: usize,
    pub features: Features,
    /// `verified`, `gap_exceeded` (the best verified candidate, above the tolerance) or
    /// `diverged` (no wingbeat).
    pub status: String,
    /// The wingbeat (`None` when diverged).
    pub params: Option<WingbeatParams>,
    /// E and terms on the optimization backend and verified on the f64 reference (NaN when
    /// diverged).
    pub energy_optimized: f64,
    pub terms_optimized: [f64; 6],
    pub energy: f64,
    pub terms: [f64; 6],
    /// |E_opt − E_f64| / E_f64.
    pub gap: f64,
    /// E of the start guess on the backend.
    pub start_energy: f64,
    pub evaluations: usize,
    pub generations: usize,
    pub seed: u64,
    /// The entries whose interpolation started this one (space-separated; empty: the scene's
    /// start guess).
    pub warm_start: String,
    /// Wall time of its optimization and verification, s (shared with the wave's others).
    pub wall_s: f64,
    /// The start its situation is (a grown entry's: a state a controller flight passed
    /// through, table `starts`); `None`: the settled state with the features set.
    pub start: Option<Box<BeatStart>>,
}

/// The table of grown entries' starts: `start`, the [`BeatStart`] as JSON (bit for bit).
pub const STARTS: &str = "starts";

fn starts_layout() -> Table {
    Table {
        name: STARTS.into(),
        columns: vec![("start".into(), ColumnType::Text)],
    }
}

/// Stores `rows` and their starts in one transaction (creating table `starts` when a row has
/// one and the database has none).
pub fn insert(store: &mut Store, rows: &[EntryRow]) -> Result<(), DbError> {
    if rows.is_empty() {
        return Ok(());
    }
    let values: Vec<(i64, Vec<Value>)> = rows.iter().map(EntryRow::values).collect();
    let starts: Vec<(i64, Vec<Value>)> = rows
        .iter()
        .filter_map(|r| {
            let json = serde_json::to_string(r.start.as_ref()?).expect("a finite start");
            Some((r.idx as i64, vec![Value::Text(json)]))
        })
        .collect();
    let (columns, start_columns) = (column_names(), vec!["start".to_string()]);
    let mut tables: Vec<crate::store::Rows<'_>> = vec![(TABLE, &columns, &values)];
    if !starts.is_empty() {
        store.ensure_table(&starts_layout())?;
        tables.push((STARTS, &start_columns, &starts));
    }
    store.insert_all(&tables)?;
    Ok(())
}

/// Column names after `idx`.
pub fn column_names() -> Vec<String> {
    layout().columns.into_iter().map(|c| c.0).collect()
}

/// The table's layout.
pub fn layout() -> Table {
    let real = |n: String| (n, ColumnType::Real);
    let mut columns: Vec<(String, ColumnType)> = Feature::ALL
        .iter()
        .map(|f| real(format!("feature.{}", f.name())))
        .collect();
    columns.push(("status".into(), ColumnType::Text));
    columns.extend(
        WingbeatParams::names()
            .iter()
            .map(|n| real(format!("param.{n}"))),
    );
    columns.push(real("energy".into()));
    columns.extend(TERMS.iter().map(|t| real(format!("e_{t}"))));
    columns.push(real("energy_optimized".into()));
    columns.extend(TERMS.iter().map(|t| real(format!("e_{t}_optimized"))));
    columns.push(real("gap".into()));
    columns.push(real("start_energy".into()));
    for n in ["evaluations", "generations", "seed"] {
        columns.push((n.into(), ColumnType::Integer));
    }
    columns.push(("warm_start".into(), ColumnType::Text));
    columns.push(real("wall_s".into()));
    Table {
        name: TABLE.into(),
        columns,
    }
}

impl EntryRow {
    /// A diverged entry `idx` with `features` and nothing else: no wingbeat, every figure NaN,
    /// no evaluations.
    pub fn diverged(idx: usize, features: &Features, warm_start: &str, wall_s: f64) -> Self {
        EntryRow {
            idx,
            features: *features,
            status: "diverged".into(),
            params: None,
            energy_optimized: f64::NAN,
            terms_optimized: [f64::NAN; 6],
            energy: f64::NAN,
            terms: [f64::NAN; 6],
            gap: f64::NAN,
            start_energy: f64::NAN,
            evaluations: 0,
            generations: 0,
            seed: 0,
            warm_start: warm_start.to_string(),
            wall_s,
            start: None,
        }
    }

    /// The row of entry `idx` with `features`, started from `warm_start`, as `result` ended.
    pub fn of(
        idx: usize,
        features: &Features,
        warm_start: &str,
        result: &BeatResult,
        wall_s: f64,
    ) -> Self {
        let mut row = Self::diverged(idx, features, warm_start, wall_s);
        match result {
            BeatResult::Accepted(a) => {
                let w: &Verification = &a.winner;
                row.status = match a.verdict {
                    Verdict::Verified => "verified",
                    Verdict::GapExceeded => "gap_exceeded",
                    Verdict::Controlled => "controlled",
                }
                .into();
                row.params = Some(w.params);
                row.energy_optimized = w.backend.energy;
                row.terms_optimized = w.backend.terms.as_array();
                row.energy = w.verified.energy;
                row.terms = w.verified.terms.as_array();
                row.gap = w.gap.energy_relative;
                row.start_energy = a.start_energy;
                row.evaluations = a.evaluations;
                row.generations = a.generations;
                row.seed = a.seed;
            }
            BeatResult::Diverged { evaluations } => row.evaluations = *evaluations,
            BeatResult::Interrupted => unreachable!("an interrupted entry is not stored"),
        }
        row
    }

    /// (idx, values) in [`column_names`] order; NaN as NULL.
    pub fn values(&self) -> (i64, Vec<Value>) {
        let real = |x: f64| {
            if x.is_finite() {
                Value::Real(x)
            } else {
                Value::Null
            }
        };
        let mut v: Vec<Value> = self.features.iter().map(|&x| real(x)).collect();
        v.push(Value::Text(self.status.clone()));
        match &self.params {
            Some(p) => v.extend(p.as_slice().iter().map(|&x| real(x))),
            None => v.extend(std::iter::repeat_n(Value::Null, N_PARAMS)),
        }
        v.push(real(self.energy));
        v.extend(self.terms.iter().map(|&x| real(x)));
        v.push(real(self.energy_optimized));
        v.extend(self.terms_optimized.iter().map(|&x| real(x)));
        v.push(real(self.gap));
        v.push(real(self.start_energy));
        v.push(Value::Integer(self.evaluations as i64));
        v.push(Value::Integer(self.generations as i64));
        // SQLite integers are i64: the seed's bits as stored.
        v.push(Value::Integer(self.seed as i64));
        v.push(Value::Text(self.warm_start.clone()));
        v.push(real(self.wall_s));
        (self.idx as i64, v)
    }

    /// The row back from its stored values.
    fn from_values(idx: i64, v: &[Value]) -> Result<Self, String> {
        let real = |k: usize| match v.get(k) {
            Some(Value::Real(x)) => Ok(*x),
            Some(Value::Integer(x)) => Ok(*x as f64),
            Some(Value::Null) => Ok(f64::NAN),
            _ => Err(format!("entry {idx}: column {k} is not a number")),
        };
        let int = |k: usize| match v.get(k) {
            Some(Value::Integer(x)) => Ok(*x),
            _ => Err(format!("entry {idx}: column {k} is not an integer")),
        };
        let text = |k: usize| match v.get(k) {
            Some(Value::Text(s)) => Ok(s.clone()),
            _ => Err(format!("entry {idx}: column {k} is not text")),
        };
        let mut k = 0;
        let mut next_real = || {
            k += 1;
            real(k - 1)
        };
        let mut features = [0.0; N_FEATURES];
        for f in &mut features {
            *f = next_real()?;
        }
        let status = text(N_FEATURES)?;
        let p0 = N_FEATURES + 1;
        let mut params = WingbeatParams::neutral();
        for j in 0..N_PARAMS {
            params.values[j] = real(p0 + j)?;
        }
        let params = (status != "diverged").then_some(params);
        let t0 = p0 + N_PARAMS;
        let terms = |at: usize| -> Result<[f64; 6], String> {
            let mut t = [0.0; 6];
            for (j, x) in t.iter_mut().enumerate() {
                *x = real(at + j)?;
            }
            Ok(t)
        };
        let i0 = t0 + 16;
        Ok(EntryRow {
            idx: idx as usize,
            features,
            status,
            params,
            energy: real(t0)?,
            terms: terms(t0 + 1)?,
            energy_optimized: real(t0 + 7)?,
            terms_optimized: terms(t0 + 8)?,
            gap: real(t0 + 14)?,
            start_energy: real(t0 + 15)?,
            evaluations: int(i0)? as usize,
            generations: int(i0 + 1)? as usize,
            seed: int(i0 + 2)? as u64,
            warm_start: text(i0 + 3)?,
            wall_s: real(i0 + 4)?,
            start: None,
        })
    }
}

/// Every entry of a database, by index.
pub fn read_rows(store: &Store) -> Result<Vec<EntryRow>, DbError> {
    let want = column_names();
    let have = store.columns(TABLE)?;
    if have != want {
        return Err(DbError::Input(format!(
            "{}: the entries table has other columns than this wingfarm writes",
            store.path().display()
        )));
    }
    let bad = |m: String| DbError::Input(format!("{}: {m}", store.path().display()));
    let mut rows: Vec<EntryRow> = store
        .rows(TABLE)?
        .iter()
        .map(|(idx, v)| EntryRow::from_values(*idx, v).map_err(bad))
        .collect::<Result<_, _>>()?;
    if store.has_table(STARTS)? {
        let mut starts: std::collections::HashMap<i64, Box<BeatStart>> = store
            .rows(STARTS)?
            .into_iter()
            .map(|(idx, v)| match v.first() {
                Some(Value::Text(json)) => serde_json::from_str(json)
                    .map(|s| (idx, Box::new(s)))
                    .map_err(|e| bad(format!("start of entry {idx}: {e}"))),
                _ => Err(bad(format!("start of entry {idx} is not text"))),
            })
            .collect::<Result<_, _>>()?;
        for r in &mut rows {
            r.start = starts.remove(&(r.idx as i64));
        }
    }
    Ok(rows)
}
