//! Results in an embedded SQLite database (the `rusqlite` crate with its bundled SQLite): a
//! `meta` table of (key, value) text pairs and result tables keyed by an integer `idx`.
//!
//! The file is opened in WAL mode and every batch of rows is one transaction
//! ([`Store::insert`]), so a process killed at any moment (`kill -9`) leaves the rows of every
//! committed batch and nothing of the batch in flight. A store is created only where no file is
//! ([`Store::create`] never overwrites); [`Store::open`] refuses a file that is not a wingfarm
//! store of the expected `format` before changing anything in it.

use std::path::{Path, PathBuf};

use rusqlite::{Connection, OpenFlags, params_from_iter, types::Value};

/// Why a store could not be created, opened, read or written; each a one-line reason.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("{0} already exists (it is never overwritten: choose another --out, or --resume it)")]
    Exists(PathBuf),
    #[error("{path}: {message}")]
    Foreign { path: PathBuf, message: String },
    #[error("{path}: {source}")]
    Sql {
        path: PathBuf,
        source: rusqlite::Error,
    },
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// SQLite type of a column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnType {
    Integer,
    Real,
    Text,
}

impl ColumnType {
    fn sql(self) -> &'static str {
        match self {
            ColumnType::Integer => "INTEGER",
            ColumnType::Real => "REAL",
            ColumnType::Text => "TEXT",
        }
    }
}

/// A result table: `idx INTEGER PRIMARY KEY` and then these columns.
#[derive(Clone, Debug)]
pub struct Table {
    pub name: String,
    pub columns: Vec<(String, ColumnType)>,
}

impl Table {
    /// `{create} name (idx INTEGER PRIMARY KEY, columns…);`
    fn create_sql(&self, create: &str) -> String {
        let cols: Vec<String> = std::iter::once("idx INTEGER PRIMARY KEY".to_string())
            .chain(
                self.columns
                    .iter()
                    .map(|(n, ty)| format!("{} {}", quoted(n), ty.sql())),
            )
            .collect();
        format!("{create} {} ({});", quoted(&self.name), cols.join(", "))
    }
}

/// SHA-256 of `bytes`, lower-case hex (what a store's meta `spec_sha256` holds).
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// A column or table name quoted for SQL (axis keys contain dots).
pub fn quoted(name: &str) -> String {
    format!("\"{}\"", name.replace('"', "\"\""))
}

/// Rows for one table: its name, the columns after `idx`, and (idx, values) per row.
pub type Rows<'r> = (&'r str, &'r [String], &'r [(i64, Vec<Value>)]);

/// An open store.
pub struct Store {
    conn: Connection,
    path: PathBuf,
}

impl Store {
    /// Creates a new store at `path` (refused if anything is there) with `meta` and the empty
    /// `tables`. `format` (e.g. `wingfarm-sweep 1`) is stored as meta `format`.
    pub fn create(
        path: &Path,
        format: &str,
        meta: &[(String, String)],
        tables: &[Table],
    ) -> Result<Self, StoreError> {
        // create_new: atomically refuses an existing file (an empty file is an empty database).
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(|e| match e.kind() {
                std::io::ErrorKind::AlreadyExists => StoreError::Exists(path.to_path_buf()),
                _ => StoreError::Io {
                    path: path.to_path_buf(),
                    source: e,
                },
            })?;
        let conn = Connection::open_with_flags(path, OpenFlags::SQLITE_OPEN_READ_WRITE)
            .map_err(|e| sql(path, e))?;
        let mut store = Self {
            conn,
            path: path.to_path_buf(),
        };
        store.pragmas()?;
        let tx = store.conn.transaction().map_err(|e| sql(path, e))?;
        tx.execute_batch("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);")
            .map_err(|e| sql(path, e))?;
        for t in tables {
            tx.execute_batch(&t.create_sql("CREATE TABLE"))
                .map_err(|e| sql(path, e))?;
        }
        let entries =
            std::iter::once(("format".to_string(), format.to_string())).chain(meta.iter().cloned());
        for (k, v) in entries {
            tx.execute("INSERT INTO meta (key, value) VALUES (?1, ?2)", [k, v])
                .map_err(|e| sql(path, e))?;
        }
        tx.commit().map_err(|e| sql(path, e))?;
        Ok(store)
    }

    /// Opens an existing store of `format`, read-write or read-only. A file that is not an
    /// SQLite database, has no `meta` table or another format is refused, unchanged.
    pub fn open(path: &Path, format: &str, write: bool) -> Result<Self, StoreError> {
        let foreign = |message: String| StoreError::Foreign {
            path: path.to_path_buf(),
            message,
        };
        if !path.is_file() {
            return Err(StoreError::Io {
                path: path.to_path_buf(),
                source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
            });
        }
        let flags = if write {
            OpenFlags::SQLITE_OPEN_READ_WRITE
        } else {
            OpenFlags::SQLITE_OPEN_READ_ONLY
        };
        let conn = Connection::open_with_flags(path, flags).map_err(|e| sql(path, e))?;
        let found: Result<String, _> =
            conn.query_row("SELECT value FROM meta WHERE key = 'format'", [], |r| {
                r.get(0)
            });
        match found {
            Ok(f) if f == format => {}
            Ok(f) => return Err(foreign(format!("a {f} database, not a {format} one"))),
            Err(_) => {
                return Err(foreign(format!(
                    "not a {format} database (no meta table with its format)"
                )));
            }
        }
        let mut store = Self {
            conn,
            path: path.to_path_buf(),
        };
        if write {
            store.pragmas()?;
        }
        Ok(store)
    }

    fn pragmas(&mut self) -> Result<(), StoreError> {
        // WAL: readers never block the writer; synchronous NORMAL: a committed transaction
        // survives the process being killed (not necessarily a power cut, which a rerun mends).
        self.conn
            .pragma_update(None, "journal_mode", "WAL")
            .and_then(|()| self.conn.pragma_update(None, "synchronous", "NORMAL"))
            .map_err(|e| sql(&self.path, e))
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Creates `table` unless the store has a table of that name.
    pub fn ensure_table(&mut self, table: &Table) -> Result<(), StoreError> {
        self.conn
            .execute_batch(&table.create_sql("CREATE TABLE IF NOT EXISTS"))
            .map_err(|e| sql(&self.path, e))
    }

    /// Whether the store has a table named `table`.
    pub fn has_table(&self, table: &str) -> Result<bool, StoreError> {
        self.conn
            .query_row(
                "SELECT COUNT(*) FROM sqlite_master WHERE type = 'table' AND name = ?1",
                [table],
                |r| r.get::<_, i64>(0),
            )
            .map(|n| n > 0)
            .map_err(|e| sql(&self.path, e))
    }

    /// Writes a consistent copy of this store to `dst` (SQLite's `VACUUM INTO`); refuses an
    /// existing `dst`.
    pub fn copy_to(&self, dst: &Path) -> Result<(), StoreError> {
        if dst.exists() {
            return Err(StoreError::Exists(dst.to_path_buf()));
        }
        let name = dst.to_str().ok_or_else(|| StoreError::Foreign {
            path: dst.to_path_buf(),
            message: "not a UTF-8 path".into(),
        })?;
        self.conn
            .execute("VACUUM INTO ?1", [name])
            .map(|_| ())
            .map_err(|e| sql(dst, e))
    }

    /// Meta value of `key`, if set.
    pub fn meta(&self, key: &str) -> Result<Option<String>, StoreError> {
        match self
            .conn
            .query_row("SELECT value FROM meta WHERE key = ?1", [key], |r| r.get(0))
        {
            Ok(v) => Ok(Some(v)),
            Err(rusqlite::Error::QueryReturnedNoRows) => Ok(None),
            Err(e) => Err(sql(&self.path, e)),
        }
    }

    /// Every meta pair, by key.
    pub fn meta_all(&self) -> Result<Vec<(String, String)>, StoreError> {
        let mut st = self
            .conn
            .prepare("SELECT key, value FROM meta ORDER BY key")
            .map_err(|e| sql(&self.path, e))?;
        st.query_map([], |r| Ok((r.get(0)?, r.get(1)?)))
            .and_then(|rows| rows.collect())
            .map_err(|e| sql(&self.path, e))
    }

    /// Sets meta `key` (inserted or replaced).
    pub fn set_meta(&mut self, key: &str, value: &str) -> Result<(), StoreError> {
        self.conn
            .execute(
                "INSERT INTO meta (key, value) VALUES (?1, ?2)
                 ON CONFLICT(key) DO UPDATE SET value = excluded.value",
                [key, value],
            )
            .map(|_| ())
            .map_err(|e| sql(&self.path, e))
    }

    /// The column names of `table` after `idx`, in order.
    pub fn columns(&self, table: &str) -> Result<Vec<String>, StoreError> {
        let st = self
            .conn
            .prepare(&format!("SELECT * FROM {} LIMIT 0", quoted(table)))
            .map_err(|e| sql(&self.path, e))?;
        let names: Vec<String> = st.column_names().map(|s| s.to_string()).collect();
        Ok(names.into_iter().skip(1).collect())
    }

    /// The indices present in `table`, ascending.
    pub fn indices(&self, table: &str) -> Result<Vec<i64>, StoreError> {
        let mut st = self
            .conn
            .prepare(&format!("SELECT idx FROM {} ORDER BY idx", quoted(table)))
            .map_err(|e| sql(&self.path, e))?;
        st.query_map([], |r| r.get(0))
            .and_then(|rows| rows.collect())
            .map_err(|e| sql(&self.path, e))
    }

    /// Inserts `rows` (each: idx, then one value per column of `columns`) in one transaction:
    /// all of them or, if anything fails or the process dies, none.
    pub fn insert(
        &mut self,
        table: &str,
        columns: &[String],
        rows: &[(i64, Vec<Value>)],
    ) -> Result<(), StoreError> {
        self.insert_all(&[(table, columns, rows)])
    }

    /// [`Store::insert`] into several tables, all in one transaction.
    pub fn insert_all(&mut self, tables: &[Rows<'_>]) -> Result<(), StoreError> {
        let path = self.path.clone();
        let tx = self.conn.transaction().map_err(|e| sql(&path, e))?;
        for &(table, columns, rows) in tables {
            let names: Vec<String> = std::iter::once("idx".to_string())
                .chain(columns.iter().map(|c| quoted(c)))
                .collect();
            let marks: Vec<String> = (1..=names.len()).map(|k| format!("?{k}")).collect();
            let mut st = tx
                .prepare(&format!(
                    "INSERT INTO {} ({}) VALUES ({})",
                    quoted(table),
                    names.join(", "),
                    marks.join(", ")
                ))
                .map_err(|e| sql(&path, e))?;
            for (idx, values) in rows {
                let all = std::iter::once(Value::Integer(*idx)).chain(values.iter().cloned());
                st.execute(params_from_iter(all))
                    .map_err(|e| sql(&path, e))?;
            }
        }
        tx.commit().map_err(|e| sql(&path, e))
    }

    /// Every row of `table` by idx: idx and the values of its columns.
    pub fn rows(&self, table: &str) -> Result<Vec<(i64, Vec<Value>)>, StoreError> {
        let n = self.columns(table)?.len();
        let mut st = self
            .conn
            .prepare(&format!("SELECT * FROM {} ORDER BY idx", quoted(table)))
            .map_err(|e| sql(&self.path, e))?;
        st.query_map([], |r| {
            let idx: i64 = r.get(0)?;
            let values = (1..=n)
                .map(|k| r.get::<_, Value>(k))
                .collect::<Result<_, _>>()?;
            Ok((idx, values))
        })
        .and_then(|rows| rows.collect())
        .map_err(|e| sql(&self.path, e))
    }

    /// The table layout of `table` as stored (for a merge to recreate it).
    pub fn table(&self, table: &str) -> Result<Table, StoreError> {
        let mut st = self
            .conn
            .prepare(&format!(
                "SELECT name, type FROM pragma_table_info({})",
                quoted(table).replace('"', "'")
            ))
            .map_err(|e| sql(&self.path, e))?;
        let cols: Vec<(String, String)> = st
            .query_map([], |r| Ok((r.get(0)?, r.get(1)?)))
            .and_then(|rows| rows.collect())
            .map_err(|e| sql(&self.path, e))?;
        Ok(Table {
            name: table.to_string(),
            columns: cols
                .into_iter()
                .filter(|(n, _)| n != "idx")
                .map(|(n, ty)| {
                    let ty = match ty.as_str() {
                        "INTEGER" => ColumnType::Integer,
                        "TEXT" => ColumnType::Text,
                        _ => ColumnType::Real,
                    };
                    (n, ty)
                })
                .collect(),
        })
    }
}

fn sql(path: &Path, source: rusqlite::Error) -> StoreError {
    StoreError::Sql {
        path: path.to_path_buf(),
        source,
    }
}
