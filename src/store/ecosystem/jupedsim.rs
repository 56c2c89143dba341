//! JuPedSim's SQLite trajectory file, database version 2 (JuPedSim 1.x's
//! `SqliteTrajectoryWriter`; PedPy's `load_trajectory_from_jupedsim_sqlite`
//! and `load_walkable_area_from_jupedsim_sqlite` read it):
//!
//! ```sql
//! CREATE TABLE trajectory_data (frame INTEGER NOT NULL, id INTEGER NOT NULL,
//!     pos_x REAL NOT NULL, pos_y REAL NOT NULL, ori_x REAL NOT NULL, ori_y REAL NOT NULL);
//! CREATE TABLE metadata (key TEXT NOT NULL UNIQUE PRIMARY KEY, value TEXT NOT NULL);
//!     -- version = 2, fps, xmin, xmax, ymin, ymax
//! CREATE TABLE geometry (hash INTEGER NOT NULL, wkt TEXT NOT NULL);
//! CREATE TABLE frame_data (frame INTEGER NOT NULL, geometry_hash INTEGER NOT NULL);
//! ```
//!
//! Positions are metres; frame `k` is at `k / fps` seconds.

use std::path::{Path, PathBuf};

use rusqlite::types::ValueRef;
use rusqlite::{params, Connection, OpenFlags};
use thiserror::Error;

use super::{grid_rows, ExportError, ExportSummary, MAX_FRAME};
use crate::store::atomic::temp_file_beside;
use crate::trajectory::TrajectorySet;

/// The `version` JuPedSim 1.x writes into `metadata` (and pedirl writes).
pub const JUPEDSIM_DB_VERSION: i64 = 2;

/// The hash pedirl gives its one geometry row (JuPedSim uses Python's
/// `hash()` of the WKT, which is salted per process; readers only join on
/// it).
const GEOMETRY_HASH: i64 = 0;

/// Columns of `trajectory_data` pedirl reads.
const TRAJECTORY_COLUMNS: [&str; 4] = ["frame", "id", "pos_x", "pos_y"];

/// Writes `set` to `path` (atomically) as a JuPedSim SQLite trajectory
/// file at `fps` frames per second (default: see
/// [`FrameGrid::of`](super::FrameGrid::of)), with `walkable_area_wkt` as
/// the geometry of every frame. Rows go frame by frame, as JuPedSim writes
/// them.
pub fn write_jupedsim_sqlite(
    path: &Path,
    set: &TrajectorySet,
    fps: Option<f64>,
    walkable_area_wkt: &str,
    bounds: [f64; 4],
) -> Result<ExportSummary, ExportError> {
    let (grid, mut rows) = grid_rows(path, set, fps)?;
    rows.sort_by_key(|r| (r.frame, r.id));
    let sqlite = |source| ExportError::Sqlite { path: path.to_path_buf(), source };
    let io = |source| ExportError::Io { path: path.to_path_buf(), source };
    let (target, tmp) = temp_file_beside(path).map_err(io)?;
    {
        let mut con = Connection::open(tmp.path()).map_err(sqlite)?;
        let tx = con.transaction().map_err(sqlite)?;
        tx.execute_batch(
            "CREATE TABLE trajectory_data (frame INTEGER NOT NULL, id INTEGER NOT NULL, \
                 pos_x REAL NOT NULL, pos_y REAL NOT NULL, ori_x REAL NOT NULL, ori_y REAL NOT NULL);
             CREATE TABLE metadata(key TEXT NOT NULL UNIQUE PRIMARY KEY, value TEXT NOT NULL);
             CREATE TABLE geometry(hash INTEGER NOT NULL, wkt TEXT NOT NULL);
             CREATE UNIQUE INDEX geometry_hash on geometry(hash);
             CREATE TABLE frame_data(frame INTEGER NOT NULL, geometry_hash INTEGER NOT NULL);",
        )
        .map_err(sqlite)?;
        let [xmin, ymin, xmax, ymax] = bounds;
        let metadata = [
            ("version", JUPEDSIM_DB_VERSION.to_string()),
            ("fps", grid.fps.to_string()),
            ("xmin", xmin.to_string()),
            ("xmax", xmax.to_string()),
            ("ymin", ymin.to_string()),
            ("ymax", ymax.to_string()),
        ];
        for (key, value) in metadata {
            tx.execute("INSERT INTO metadata VALUES(?1, ?2)", params![key, value]).map_err(sqlite)?;
        }
        tx.execute("INSERT INTO geometry VALUES(?1, ?2)", params![GEOMETRY_HASH, walkable_area_wkt]).map_err(sqlite)?;
        {
            let mut insert =
                tx.prepare("INSERT INTO trajectory_data VALUES(?1, ?2, ?3, ?4, ?5, ?6)").map_err(sqlite)?;
            let mut frame = tx.prepare("INSERT INTO frame_data VALUES(?1, ?2)").map_err(sqlite)?;
            let mut last = None;
            for r in &rows {
                insert
                    .execute(params![r.frame, r.id, r.position[0], r.position[1], r.orientation[0], r.orientation[1]])
                    .map_err(sqlite)?;
                if last != Some(r.frame) {
                    frame.execute(params![r.frame, GEOMETRY_HASH]).map_err(sqlite)?;
                    last = Some(r.frame);
                }
            }
        }
        tx.execute_batch("CREATE INDEX frame_id_idx ON trajectory_data(frame, id);").map_err(sqlite)?;
        tx.commit().map_err(sqlite)?;
        con.close().map_err(|(_, e)| sqlite(e))?;
    }
    tmp.as_file().sync_all().map_err(io)?;
    tmp.persist(&target).map_err(|e| io(e.error))?;
    Ok(ExportSummary::of(path, grid.fps, set, &rows))
}

/// One row of `trajectory_data`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JupedsimRow {
    /// Frame number.
    pub frame: i64,
    /// Agent id.
    pub id: i64,
    /// Position, metres.
    pub position: [f64; 2],
    /// 1-based number of the row in `(frame, id)` order.
    pub row: usize,
}

/// What [`read_jupedsim_sqlite`] read.
#[derive(Debug, Clone, PartialEq)]
pub struct JupedsimFile {
    /// `metadata` `version` (absent in files of JuPedSim before 1.1).
    pub version: Option<i64>,
    /// `metadata` `fps`: frames per second.
    pub fps: f64,
    /// The rows of `trajectory_data`, ordered by frame, then id.
    pub rows: Vec<JupedsimRow>,
    /// The WKT texts of `geometry` (empty when the table is absent).
    pub geometry: Vec<String>,
}

/// Why a JuPedSim SQLite file could not be read. Every variant names the
/// file, and where it applies the table, column and row.
#[derive(Debug, Error)]
pub enum JupedsimError {
    /// The file does not exist or cannot be opened.
    #[error("{}: cannot open: {source}", .path.display())]
    Open {
        /// File.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: rusqlite::Error,
    },
    /// A table JuPedSim always writes is missing.
    #[error("{}: no table `{table}` (tables: {found}); not a JuPedSim trajectory file", .path.display())]
    MissingTable {
        /// File.
        path: PathBuf,
        /// The table.
        table: &'static str,
        /// The tables the file has, comma separated.
        found: String,
    },
    /// A column is missing from a table.
    #[error("{}: table `{table}` has no column `{column}` (columns: {found})", .path.display())]
    MissingColumn {
        /// File.
        path: PathBuf,
        /// The table.
        table: &'static str,
        /// The column.
        column: &'static str,
        /// The columns it has, comma separated.
        found: String,
    },
    /// `metadata` lacks a key.
    #[error("{}: table `metadata` has no key `{key}`", .path.display())]
    MissingKey {
        /// File.
        path: PathBuf,
        /// The key.
        key: &'static str,
    },
    /// A value has the wrong type or range.
    #[error("{}: table `{table}`, column `{column}`, {at}: {detail}", .path.display())]
    BadValue {
        /// File.
        path: PathBuf,
        /// The table.
        table: &'static str,
        /// The column.
        column: &'static str,
        /// Where: "row N (in frame, id order)" or "key K".
        at: String,
        /// What is wrong.
        detail: String,
    },
    /// The table has no rows.
    #[error("{}: table `trajectory_data` has no rows", .path.display())]
    NoRows {
        /// File.
        path: PathBuf,
    },
    /// SQLite failed to read a table (a truncated or damaged file, or not
    /// an SQLite database at all).
    #[error("{}: cannot read table `{table}`: {source} (truncated or not an SQLite database?)", .path.display())]
    Read {
        /// File.
        path: PathBuf,
        /// The table being read.
        table: &'static str,
        /// Underlying error.
        #[source]
        source: rusqlite::Error,
    },
}

/// Reads the trajectories, frame rate and geometry of a JuPedSim SQLite
/// trajectory file (read only; the file is never changed).
pub fn read_jupedsim_sqlite(path: &Path) -> Result<JupedsimFile, JupedsimError> {
    let mut rows = Vec::new();
    let header = stream_jupedsim_sqlite(path, path, |row| {
        rows.push(row);
        Ok::<(), JupedsimError>(())
    })?;
    Ok(JupedsimFile { version: header.version, fps: header.fps, rows, geometry: header.geometry })
}

/// What a JuPedSim SQLite trajectory file holds besides its rows.
#[derive(Debug, Clone, PartialEq)]
pub struct JupedsimHeader {
    /// `metadata` `version` (absent in files of JuPedSim before 1.1).
    pub version: Option<i64>,
    /// `metadata` `fps`: frames per second.
    pub fps: f64,
    /// The WKT texts of `geometry` (empty when the table is absent).
    pub geometry: Vec<String>,
}

/// Reads the file `file` (named `path` in errors) as
/// [`read_jupedsim_sqlite`] does, but hands each row of
/// `trajectory_data` (frame, id order) to `on_row` as it is read instead
/// of collecting them, so that a file of any size is read in bounded
/// memory; `on_row`'s error stops the read. Returns the rest of the file.
pub fn stream_jupedsim_sqlite<E: From<JupedsimError>>(
    file: &Path,
    path: &Path,
    mut on_row: impl FnMut(JupedsimRow) -> Result<(), E>,
) -> Result<JupedsimHeader, E> {
    let mut failed = None;
    let header = read_rows(file, path, &mut |row| match on_row(row) {
        Ok(()) => true,
        Err(e) => {
            failed = Some(e);
            false
        }
    });
    match failed {
        Some(e) => Err(e),
        None => Ok(header?),
    }
}

/// The reading behind [`stream_jupedsim_sqlite`]: `on_row` returns false
/// to stop.
fn read_rows(
    file: &Path,
    path: &Path,
    on_row: &mut dyn FnMut(JupedsimRow) -> bool,
) -> Result<JupedsimHeader, JupedsimError> {
    let open = |source| JupedsimError::Open { path: path.to_path_buf(), source };
    if let Err(e) = std::fs::metadata(file) {
        return Err(open(rusqlite::Error::SqliteFailure(
            rusqlite::ffi::Error::new(rusqlite::ffi::SQLITE_CANTOPEN),
            Some(e.to_string()),
        )));
    }
    let con = Connection::open_with_flags(file, OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX)
        .map_err(open)?;
    let read = |table| move |source| JupedsimError::Read { path: path.to_path_buf(), table, source };

    let tables = names(&con, "SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name", [])
        .map_err(read("sqlite_master"))?;
    for table in ["trajectory_data", "metadata"] {
        if !tables.iter().any(|t| t == table) {
            return Err(JupedsimError::MissingTable { path: path.to_path_buf(), table, found: list(&tables) });
        }
    }
    let columns =
        |table: &'static str| names(&con, "SELECT name FROM pragma_table_info(?1)", [table]).map_err(read(table));
    let found = columns("trajectory_data")?;
    for column in TRAJECTORY_COLUMNS {
        if !found.iter().any(|c| c == column) {
            return Err(JupedsimError::MissingColumn {
                path: path.to_path_buf(),
                table: "trajectory_data",
                column,
                found: list(&found),
            });
        }
    }
    let found = columns("metadata")?;
    for column in ["key", "value"] {
        if !found.iter().any(|c| c == column) {
            return Err(JupedsimError::MissingColumn {
                path: path.to_path_buf(),
                table: "metadata",
                column,
                found: list(&found),
            });
        }
    }

    let metadata = |key: &'static str| -> Result<Option<String>, JupedsimError> {
        let mut stmt = con.prepare("SELECT value FROM metadata WHERE key = ?1").map_err(read("metadata"))?;
        let mut rows = stmt.query([key]).map_err(read("metadata"))?;
        match rows.next().map_err(read("metadata"))? {
            None => Ok(None),
            Some(row) => {
                let value = row.get_ref(0).map_err(read("metadata"))?;
                Ok(Some(match value {
                    ValueRef::Text(t) => String::from_utf8_lossy(t).into_owned(),
                    ValueRef::Integer(i) => i.to_string(),
                    ValueRef::Real(r) => r.to_string(),
                    ValueRef::Null | ValueRef::Blob(_) => String::new(),
                }))
            }
        }
    };
    let bad_key = |key: &str, detail: String| JupedsimError::BadValue {
        path: path.to_path_buf(),
        table: "metadata",
        column: "value",
        at: format!("key `{key}`"),
        detail,
    };
    let fps_text =
        metadata("fps")?.ok_or_else(|| JupedsimError::MissingKey { path: path.to_path_buf(), key: "fps" })?;
    let fps: f64 = fps_text
        .trim()
        .parse()
        .ok()
        .filter(|f: &f64| f.is_finite() && *f > 0.0)
        .ok_or_else(|| bad_key("fps", format!("{fps_text:?} is not a positive frame rate")))?;
    let version = match metadata("version")? {
        None => None,
        Some(text) => Some(
            text.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.fract() == 0.0)
                .map(|v| v as i64)
                .ok_or_else(|| bad_key("version", format!("{text:?} is not a whole number")))?,
        ),
    };

    let mut stmt = con
        .prepare("SELECT frame, id, pos_x, pos_y FROM trajectory_data ORDER BY frame, id")
        .map_err(read("trajectory_data"))?;
    let mut query = stmt.query([]).map_err(read("trajectory_data"))?;
    let mut read_rows = 0;
    while let Some(row) = query.next().map_err(read("trajectory_data"))? {
        let n = read_rows + 1;
        let bad = |column: &'static str, detail: String| JupedsimError::BadValue {
            path: path.to_path_buf(),
            table: "trajectory_data",
            column,
            at: format!("row {n} (in frame, id order)"),
            detail,
        };
        let value = |i: usize| row.get_ref(i).map_err(read("trajectory_data"));
        let whole = |i: usize, column: &'static str| -> Result<i64, JupedsimError> {
            match value(i)? {
                ValueRef::Integer(v) => Ok(v),
                // JuPedSim's Python writer stores `iteration / n`, a float,
                // which SQLite keeps as REAL when the column is untyped.
                ValueRef::Real(v) if v.fract() == 0.0 && v.abs() <= MAX_FRAME => Ok(v as i64),
                other => Err(bad(column, format!("expected a whole number, found {}", describe(other)))),
            }
        };
        let real = |i: usize, column: &'static str| -> Result<f64, JupedsimError> {
            match value(i)? {
                ValueRef::Real(v) if v.is_finite() => Ok(v),
                ValueRef::Integer(v) => Ok(v as f64),
                other => Err(bad(column, format!("expected a finite number, found {}", describe(other)))),
            }
        };
        let frame = whole(0, "frame")?;
        let id = whole(1, "id")?;
        if id < 0 {
            return Err(bad("id", format!("negative id {id}")));
        }
        let position = [real(2, "pos_x")?, real(3, "pos_y")?];
        read_rows = n;
        if !on_row(JupedsimRow { frame, id, position, row: n }) {
            break;
        }
    }
    if read_rows == 0 {
        return Err(JupedsimError::NoRows { path: path.to_path_buf() });
    }
    let geometry = if tables.iter().any(|t| t == "geometry") {
        names(&con, "SELECT wkt FROM geometry", []).map_err(read("geometry"))?
    } else {
        Vec::new()
    };
    Ok(JupedsimHeader { version, fps, geometry })
}

/// The first column of every row of `sql`, as text.
fn names<P: rusqlite::Params>(con: &Connection, sql: &str, params: P) -> rusqlite::Result<Vec<String>> {
    let mut stmt = con.prepare(sql)?;
    let rows = stmt.query_map(params, |row| row.get::<_, String>(0))?;
    rows.collect()
}

fn list(names: &[String]) -> String {
    if names.is_empty() {
        "none".into()
    } else {
        names.join(", ")
    }
}

fn describe(value: ValueRef<'_>) -> String {
    match value {
        ValueRef::Null => "NULL".into(),
        ValueRef::Integer(v) => format!("integer {v}"),
        ValueRef::Real(v) => format!("number {v}"),
        ValueRef::Text(t) => format!("text {:?}", String::from_utf8_lossy(t)),
        ValueRef::Blob(b) => format!("a blob of {} bytes", b.len()),
    }
}
