//! Parquet files of named, typed columns: written through a temporary file, read back typed.
//!
//! A file is written by a [`TableWriter`]: [`TableWriter::create`] opens a temporary dot-file of
//! this process next to the final path `DIR/NAME` ([`super::files::temp_path_for`]), each
//! [`TableWriter::write`] appends one [`Table`] as one row group, and [`TableWriter::finish`]
//! closes the file and renames it onto the final path ([`TableWriter::close`] stops short of the
//! rename, for a set of files that [`super::files::commit`] moves into place together). A writer
//! dropped before `finish` (an error mid-run) removes its temporary file, so nothing half-written
//! ever carries the final name, and a file replaced with `force` stays intact until its
//! replacement is complete. Columns are snappy-compressed; the key-value metadata goes into the
//! Parquet footer's `key_value_metadata`, where pyarrow, DuckDB and other readers show it.
//!
//! [`read_table`] reads a whole file back with typed accessors; [`read_column_f64_opt`] reads a
//! single column, so summaries of big files need not load every column.

use std::collections::{BTreeMap, HashSet};
use std::fs::File;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use ::parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use ::parquet::arrow::{ArrowWriter, ProjectionMask, ARROW_SCHEMA_META_KEY};
use ::parquet::basic::Compression;
use ::parquet::errors::ParquetError;
use ::parquet::file::metadata::KeyValue;
use ::parquet::file::properties::{EnabledStatistics, WriterProperties};
use arrow::array::{Array, ArrayRef, AsArray, BooleanArray, Float64Array, Int64Array, ListArray, StringArray};
use arrow::buffer::OffsetBuffer;
use arrow::datatypes::{DataType, Field, Float64Type, Int64Type, Schema, SchemaRef};
use arrow::error::ArrowError;
use arrow::record_batch::RecordBatch;

use super::files::{commit, refuse_existing, Staged, TempFile};

/// Everything that can go wrong writing or reading a Parquet file; each message names the file
/// and, where one is at fault, the column.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// An operating-system call on `path` failed; `action` says which ("create", "rename", ...).
    #[error("cannot {action} `{}`: {source}", .path.display())]
    Io {
        /// What was being done to the file, as a verb phrase.
        action: &'static str,
        /// The file it was done to.
        path: PathBuf,
        /// The operating system's error.
        source: io::Error,
    },
    /// The temporary file of `path` cannot be created (an unwritable or missing directory).
    #[error("cannot create `{}` (the temporary file of `{}`): {source}", .temp.display(), .path.display())]
    CreateTemp {
        /// The temporary file.
        temp: PathBuf,
        /// The file it was to become.
        path: PathBuf,
        /// The operating system's error.
        source: io::Error,
    },
    /// A temporary file of `path` is locked by a task that is still writing it.
    #[error(
        "`{}` (a temporary file of `{}`) is locked by a task still writing it (`<host>.<pid>.<n>` \
         in its name: {writer}): another task is running this shard now; stop it or let it finish",
        .temp.display(),
        .path.display()
    )]
    TempInUse {
        temp: PathBuf,
        path: PathBuf,
        /// The writer's host, process and number, from the temp's name.
        writer: String,
    },
    /// The final path exists and the writer was not asked to replace it.
    #[error("`{}` already exists; --force replaces it", .path.display())]
    AlreadyExists {
        /// The existing file.
        path: PathBuf,
    },
    /// The final path names no file: it ends in `..` or a root, or it is a directory.
    #[error("`{}` does not name a file", .path.display())]
    NotAFilePath {
        /// The path given.
        path: PathBuf,
    },
    /// A metadata key is the one the Parquet writer reserves for the Arrow schema.
    #[error("metadata key `{key}` for `{}` is reserved for the Arrow schema", .path.display())]
    ReservedMetadataKey {
        /// The reserved key.
        key: String,
        /// The file being written.
        path: PathBuf,
    },
    /// A table to write has no column, so it has no row count and no schema.
    #[error("a table written to `{}` has no column", .path.display())]
    EmptyTable {
        /// The file being written.
        path: PathBuf,
    },
    /// Two columns of a table share a name, which would make reading by name ambiguous.
    #[error("column `{column}` appears twice in a table written to `{}`", .path.display())]
    DuplicateColumn {
        /// The repeated name.
        column: String,
        /// The file being written.
        path: PathBuf,
    },
    /// A column's row count differs from the table's first column.
    #[error(
        "column `{column}` has {len} rows but column `{first_column}` has {first_len} \
         in a table written to `{}`",
        .path.display()
    )]
    LengthMismatch {
        /// The column whose length differs.
        column: String,
        /// Its number of rows.
        len: usize,
        /// The table's first column, which sets the row count.
        first_column: String,
        /// The first column's number of rows.
        first_len: usize,
        /// The file being written.
        path: PathBuf,
    },
    /// A list column holds more values than 32-bit Arrow list offsets can address.
    #[error(
        "list column `{column}` holds more values than one row group of `{}` can index",
        .path.display()
    )]
    ListTooLong {
        /// The list column.
        column: String,
        /// The file being written.
        path: PathBuf,
    },
    /// A later table does not have the schema the first table of the file fixed.
    #[error(
        "a table written to `{}` differs from the file's schema at column `{column}`: \
         expected {expected}, found {found}",
        .path.display()
    )]
    SchemaMismatch {
        /// The first column (by position) that differs.
        column: String,
        /// That position in the file's schema, described.
        expected: String,
        /// That position in the new table, described.
        found: String,
        /// The file being written.
        path: PathBuf,
    },
    /// [`TableWriter::finish`] was called before any table was written, so there is no schema.
    #[error("no table was written to `{}`", .path.display())]
    NothingWritten {
        /// The file that would have been written.
        path: PathBuf,
    },
    /// A column asked for by name is not in the file.
    #[error("`{}` has no column `{column}`", .path.display())]
    MissingColumn {
        /// The name asked for.
        column: String,
        /// The file read.
        path: PathBuf,
    },
    /// A column asked for has another type than the accessor reads.
    #[error("column `{column}` of `{}` is {found}, not {expected}", .path.display())]
    WrongType {
        /// The column.
        column: String,
        /// The type the accessor reads.
        expected: &'static str,
        /// The column's Arrow type.
        found: DataType,
        /// The file read.
        path: PathBuf,
    },
    /// A column read by a non-nullable accessor holds nulls.
    #[error("column `{column}` of `{}` holds nulls; read it with an `opt_` accessor", .path.display())]
    UnexpectedNull {
        /// The column.
        column: String,
        /// The file read.
        path: PathBuf,
    },
    /// The Parquet library failed on `path`.
    #[error("parquet error on `{}`: {source}", .path.display())]
    Parquet {
        /// The file written or read.
        path: PathBuf,
        /// The library's error.
        source: ParquetError,
    },
    /// The Arrow library failed on data for `path`.
    #[error("arrow error on `{}`: {source}", .path.display())]
    Arrow {
        /// The file written or read.
        path: PathBuf,
        /// The library's error.
        source: ArrowError,
    },
}

/// One column of values, one per row, typed as it will be in the file.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// `float64`, non-nullable. NaN and ±inf are stored bit-exact.
    F64(Vec<f64>),
    /// `float64`, nullable: `None` is a Parquet null.
    OptF64(Vec<Option<f64>>),
    /// `int64`, non-nullable.
    I64(Vec<i64>),
    /// `int64`, nullable: `None` is a Parquet null.
    OptI64(Vec<Option<i64>>),
    /// `bool`, non-nullable.
    Bool(Vec<bool>),
    /// `utf8` string, non-nullable.
    Utf8(Vec<String>),
    /// `utf8` string, nullable: `None` is a Parquet null.
    OptUtf8(Vec<Option<String>>),
    /// `list<float64>`, non-nullable, with non-nullable items; a row may be an empty list. Used
    /// for per-tooth values: the list index is the tooth index.
    ListF64(Vec<Vec<f64>>),
}

impl Column {
    /// The number of rows.
    pub fn len(&self) -> usize {
        match self {
            Column::F64(values) => values.len(),
            Column::OptF64(values) => values.len(),
            Column::I64(values) => values.len(),
            Column::OptI64(values) => values.len(),
            Column::Bool(values) => values.len(),
            Column::Utf8(values) => values.len(),
            Column::OptUtf8(values) => values.len(),
            Column::ListF64(values) => values.len(),
        }
    }

    /// Whether the column has no row.
    /// Appends `other`'s values; `None` (nothing changed) when the variants differ.
    fn append(&mut self, other: Column) -> Option<()> {
        match (self, other) {
            (Column::F64(a), Column::F64(b)) => a.extend(b),
            (Column::OptF64(a), Column::OptF64(b)) => a.extend(b),
            (Column::I64(a), Column::I64(b)) => a.extend(b),
            (Column::OptI64(a), Column::OptI64(b)) => a.extend(b),
            (Column::Bool(a), Column::Bool(b)) => a.extend(b),
            (Column::Utf8(a), Column::Utf8(b)) => a.extend(b),
            (Column::OptUtf8(a), Column::OptUtf8(b)) => a.extend(b),
            (Column::ListF64(a), Column::ListF64(b)) => a.extend(b),
            _ => return None,
        }
        Some(())
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The Arrow field this column becomes under `name`.
    fn field(&self, name: &str) -> Field {
        let (data_type, nullable) = match self {
            Column::F64(_) => (DataType::Float64, false),
            Column::OptF64(_) => (DataType::Float64, true),
            Column::I64(_) => (DataType::Int64, false),
            Column::OptI64(_) => (DataType::Int64, true),
            Column::Bool(_) => (DataType::Boolean, false),
            Column::Utf8(_) => (DataType::Utf8, false),
            Column::OptUtf8(_) => (DataType::Utf8, true),
            Column::ListF64(_) => (DataType::List(Arc::new(list_item_field())), false),
        };
        Field::new(name, data_type, nullable)
    }

    /// The Arrow array holding the values; numeric vectors are moved, not copied. `name` and
    /// `path` are the column and file, named in errors.
    fn into_array(self, name: &str, path: &Path) -> Result<ArrayRef, OutputError> {
        let array: ArrayRef = match self {
            Column::F64(values) => Arc::new(Float64Array::from(values)),
            Column::OptF64(values) => Arc::new(Float64Array::from(values)),
            Column::I64(values) => Arc::new(Int64Array::from(values)),
            Column::OptI64(values) => Arc::new(Int64Array::from(values)),
            Column::Bool(values) => Arc::new(BooleanArray::from(values)),
            Column::Utf8(values) => Arc::new(StringArray::from_iter_values(values)),
            Column::OptUtf8(values) => Arc::new(StringArray::from(values)),
            Column::ListF64(rows) => Arc::new(list_array(rows, name, path)?),
        };
        Ok(array)
    }
}

/// The item field of every `list<float64>` column: named `item` as Arrow names it, non-nullable.
fn list_item_field() -> Field {
    Field::new_list_field(DataType::Float64, false)
}

/// The `list<float64>` array of `rows` (column `name` of file `path`), its values flattened into
/// one buffer.
fn list_array(rows: Vec<Vec<f64>>, name: &str, path: &Path) -> Result<ListArray, OutputError> {
    let offsets = OffsetBuffer::try_from_lengths(rows.iter().map(Vec::len)).map_err(|_| OutputError::ListTooLong {
        column: name.to_owned(),
        path: path.to_owned(),
    })?;
    let values: Vec<f64> = rows.into_iter().flatten().collect();
    let item = Arc::new(list_item_field());
    Ok(ListArray::new(
        item,
        offsets,
        Arc::new(Float64Array::from(values)),
        None,
    ))
}

/// Named columns of equal length, in file order: one row group of a file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// `(name, column)` pairs; names are unique, lengths equal.
    pub columns: Vec<(String, Column)>,
}

impl Table {
    /// A table without columns, to [`push`](Table::push) onto.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends `column` under `name`, after the columns already there.
    /// Rows (the length of the first column; 0 without columns).
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |(_, c)| c.len())
    }

    /// Appends the rows of `other`, which must have the same column names and types in the
    /// same order; on a mismatch nothing is changed and the first differing column is named.
    pub fn append(&mut self, other: Table) -> Result<(), String> {
        let same = self.columns.len() == other.columns.len()
            && self
                .columns
                .iter()
                .zip(&other.columns)
                .all(|((a, x), (b, y))| a == b && std::mem::discriminant(x) == std::mem::discriminant(y));
        if !same {
            let at = self
                .columns
                .iter()
                .zip(&other.columns)
                .position(|((a, _), (b, _))| a != b);
            return Err(format!(
                "tables differ at column {}",
                at.unwrap_or(self.columns.len().min(other.columns.len()))
            ));
        }
        for ((_, a), (_, b)) in self.columns.iter_mut().zip(other.columns) {
            a.append(b).expect("variants checked above");
        }
        Ok(())
    }

    pub fn push(&mut self, name: impl Into<String>, column: Column) {
        self.columns.push((name.into(), column));
    }

    /// The Arrow batch of this table; `path` is the file it is for, named in errors.
    fn into_record_batch(self, path: &Path) -> Result<RecordBatch, OutputError> {
        self.check_shape(path)?;
        let fields: Vec<Field> = self.columns.iter().map(|(name, column)| column.field(name)).collect();
        let arrays = self
            .columns
            .into_iter()
            .map(|(name, column)| column.into_array(&name, path))
            .collect::<Result<Vec<_>, _>>()?;
        RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays).map_err(|source| OutputError::Arrow {
            path: path.to_owned(),
            source,
        })
    }

    /// Checks there is at least one column, names are unique and lengths are equal.
    fn check_shape(&self, path: &Path) -> Result<(), OutputError> {
        let Some((first_column, first)) = self.columns.first() else {
            return Err(OutputError::EmptyTable { path: path.to_owned() });
        };
        let mut names = HashSet::new();
        for (name, column) in &self.columns {
            if !names.insert(name.as_str()) {
                return Err(OutputError::DuplicateColumn {
                    column: name.clone(),
                    path: path.to_owned(),
                });
            }
            if column.len() != first.len() {
                return Err(OutputError::LengthMismatch {
                    column: name.clone(),
                    len: column.len(),
                    first_column: first_column.clone(),
                    first_len: first.len(),
                    path: path.to_owned(),
                });
            }
        }
        Ok(())
    }
}

/// A Parquet file being written, one row group per [`write`](TableWriter::write), under a
/// temporary name until [`finish`](TableWriter::finish) renames it into place.
pub struct TableWriter {
    /// Where the file ends up.
    final_path: PathBuf,
    /// Whether an existing file at `final_path` may be replaced.
    force: bool,
    /// Snappy, the caller's key-value metadata, one row group per write.
    properties: WriterProperties,
    /// The temporary file, until the first write hands it to the Arrow writer.
    file: Option<File>,
    /// Opened by the first write, with the schema that write fixed.
    writer: Option<(ArrowWriter<File>, SchemaRef)>,
    /// The temporary file's name; dropped after `writer`, it removes the file unless it was
    /// moved into place.
    temp: TempFile,
}

impl TableWriter {
    /// Starts writing the file that will be `final_path`, with the key-value `metadata` in its
    /// footer.
    ///
    /// Fails if `final_path` exists and `force` is false. With `force`, an existing file is only
    /// replaced by [`finish`](TableWriter::finish). Creates the temporary file now, so that an
    /// unwritable directory fails before any work is done.
    pub fn create(final_path: &Path, metadata: &[(String, String)], force: bool) -> Result<Self, OutputError> {
        refuse_existing(final_path, force)?;
        let properties = writer_properties(final_path, metadata)?;
        let (temp, file) = TempFile::create(final_path)?;
        Ok(Self {
            final_path: final_path.to_owned(),
            force,
            properties,
            file: Some(file),
            writer: None,
            temp,
        })
    }

    /// The temporary file being written.
    pub fn temp_path(&self) -> &Path {
        self.temp.path()
    }

    /// Writes `table` as one row group. The first table fixes the file's schema (names, order,
    /// types, nullability); a later table with another schema is an error naming the first
    /// column that differs, and leaves the writer usable.
    pub fn write(&mut self, table: Table) -> Result<(), OutputError> {
        let path = &self.final_path;
        let batch = table.into_record_batch(path)?;
        let writer = match (&mut self.writer, self.file.take()) {
            (Some((writer, schema)), _) => {
                check_same_schema(schema, &batch.schema(), path)?;
                writer
            }
            (None, file) => {
                let file = file.expect("the file until the first write");
                let writer = ArrowWriter::try_new(file, batch.schema(), Some(self.properties.clone()))
                    .map_err(|e| parquet_error(path, e))?;
                &mut self.writer.insert((writer, batch.schema())).0
            }
        };
        writer.write(&batch).map_err(|e| parquet_error(path, e))?;
        writer.flush().map_err(|e| parquet_error(path, e))
    }

    /// Adds `metadata` to the footer's key-value metadata, for what is known only when the
    /// rows are written (a stopped study's count). After the first write; a key given at
    /// [`TableWriter::create`] must not be repeated.
    pub fn append_metadata(&mut self, metadata: &[(String, String)]) -> Result<(), OutputError> {
        let (writer, _) = self.writer.as_mut().ok_or_else(|| OutputError::NothingWritten {
            path: self.final_path.clone(),
        })?;
        for (key, value) in metadata {
            writer.append_key_value_metadata(KeyValue::new(key.clone(), value.clone()));
        }
        Ok(())
    }

    /// Closes the file and syncs it to disk: complete under its temporary name, for
    /// [`commit`] to move into place (with the other files of its set). Fails, removing the
    /// temporary file, if nothing was written.
    pub fn close(mut self) -> Result<Staged, OutputError> {
        let (writer, _) = self.writer.take().ok_or_else(|| OutputError::NothingWritten {
            path: self.final_path.clone(),
        })?;
        let file = writer
            .into_inner()
            .map_err(|source| parquet_error(&self.final_path, source))?;
        file.sync_all().map_err(|source| OutputError::Io {
            action: "sync",
            path: self.temp.path().to_owned(),
            source,
        })?;
        drop(file);
        Ok(Staged::new(self.temp, self.final_path, self.force))
    }

    /// Closes the file, syncs it to disk and renames it onto the final path. Fails, removing the
    /// temporary file, if nothing was written or if the final path appeared meanwhile without
    /// `force`.
    pub fn finish(self) -> Result<(), OutputError> {
        commit(vec![self.close()?], &[]).map(|_| ())
    }
}

/// `source`, attributed to the file `path`.
fn parquet_error(path: &Path, source: ParquetError) -> OutputError {
    OutputError::Parquet {
        path: path.to_owned(),
        source,
    }
}

/// Writes `table` as the whole file `final_path`: [`stage_table`], then [`commit`].
pub fn write_table(
    final_path: &Path,
    table: Table,
    metadata: &[(String, String)],
    force: bool,
) -> Result<(), OutputError> {
    commit(vec![stage_table(final_path, table, metadata, force)?], &[]).map(|_| ())
}

/// Writes `table` as the whole file `final_path`, complete under its temporary name, for
/// [`commit`]: [`TableWriter::create`], one [`TableWriter::write`], [`TableWriter::close`].
pub fn stage_table(
    final_path: &Path,
    table: Table,
    metadata: &[(String, String)],
    force: bool,
) -> Result<Staged, OutputError> {
    let mut writer = TableWriter::create(final_path, metadata, force)?;
    writer.write(table)?;
    writer.close()
}

/// [`OutputError::AlreadyExists`] for the first of `paths` that exists, unless `force`:
/// checked before any work whose output could then not be written.
pub fn refuse_any_existing(paths: &[&Path], force: bool) -> Result<(), OutputError> {
    paths.iter().try_for_each(|p| refuse_existing(p, force))
}

/// The key every file written carries: the version of drumdrive's file schemas (columns,
/// keys and files), raised with every change that `CHANGELOG.md` records.
pub const SCHEMA_VERSION_KEY: &str = "drumdrive.schema_version";

/// The current schema version (see `CHANGELOG.md`).
pub const SCHEMA_VERSION: u32 = 4;

/// Snappy compression, `metadata` and the [`SCHEMA_VERSION_KEY`] as the footer's key-value
/// metadata, and no row-group size
/// limit, so that each write is exactly one row group.
fn writer_properties(path: &Path, metadata: &[(String, String)]) -> Result<WriterProperties, OutputError> {
    if let Some((key, _)) = metadata.iter().find(|(key, _)| key == ARROW_SCHEMA_META_KEY) {
        return Err(OutputError::ReservedMetadataKey {
            key: key.clone(),
            path: path.to_owned(),
        });
    }
    let schema_version = (SCHEMA_VERSION_KEY.to_string(), SCHEMA_VERSION.to_string());
    let key_values = metadata
        .iter()
        .filter(|(key, _)| key != SCHEMA_VERSION_KEY)
        .chain(std::iter::once(&schema_version))
        .map(|(key, value)| KeyValue::new(key.clone(), value.clone()))
        .collect();
    Ok(WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_key_value_metadata(Some(key_values))
        .set_max_row_group_row_count(None)
        .set_max_row_group_bytes(None)
        // No statistics: the writer keeps every row group's metadata until it closes, and
        // per-column min/max (and page indexes) would grow a million-instance study's footer,
        // and the writer's memory, by tens of megabytes.
        .set_statistics_enabled(EnabledStatistics::None)
        .build())
}

/// Fails, naming the first column (by position) that differs, unless `found` has the same
/// fields as `expected`.
fn check_same_schema(expected: &Schema, found: &Schema, path: &Path) -> Result<(), OutputError> {
    let width = expected.fields().len().max(found.fields().len());
    for index in 0..width {
        let old = expected.fields().get(index);
        let new = found.fields().get(index);
        if old != new {
            let column = old.or(new).map(|field| field.name().clone());
            return Err(OutputError::SchemaMismatch {
                column: column.unwrap_or_default(),
                expected: describe_field(old.map(|field| field.as_ref())),
                found: describe_field(new.map(|field| field.as_ref())),
                path: path.to_owned(),
            });
        }
    }
    Ok(())
}

/// `` `name` TYPE [not null] ``, or `no column` past the end of a schema.
fn describe_field(field: Option<&Field>) -> String {
    match field {
        Some(field) if field.is_nullable() => format!("`{}` {}", field.name(), field.data_type()),
        Some(field) => format!("`{}` {} not null", field.name(), field.data_type()),
        None => "no column".to_owned(),
    }
}

/// A Parquet file read back: its schema, key-value metadata and rows, with typed accessors.
#[derive(Debug, Clone)]
pub struct ReadTable {
    /// The file read, named in errors.
    path: PathBuf,
    /// The Arrow schema of the columns read.
    schema: SchemaRef,
    /// The footer's key-value metadata, without the Arrow schema entry.
    metadata: BTreeMap<String, String>,
    /// The number of row groups in the file.
    num_row_groups: usize,
    /// The rows, in file order.
    batches: Vec<RecordBatch>,
}

impl ReadTable {
    /// The Arrow schema: column names in order, their types and nullability.
    pub fn schema(&self) -> &Schema {
        &self.schema
    }

    /// The column names, in file order.
    pub fn column_names(&self) -> Vec<&str> {
        self.schema.fields().iter().map(|field| field.name().as_str()).collect()
    }

    /// The Arrow type of column `name`.
    pub fn data_type(&self, name: &str) -> Result<&DataType, OutputError> {
        let index = self.column_index(name)?;
        Ok(self.schema.field(index).data_type())
    }

    /// The footer's key-value metadata, without the `ARROW:schema` entry the writer adds; a key
    /// without a value reads as an empty string.
    pub fn metadata(&self) -> &BTreeMap<String, String> {
        &self.metadata
    }

    /// The number of row groups in the file (one per [`TableWriter::write`]).
    pub fn num_row_groups(&self) -> usize {
        self.num_row_groups
    }

    /// The number of rows, all row groups together.
    pub fn num_rows(&self) -> usize {
        self.batches.iter().map(RecordBatch::num_rows).sum()
    }

    /// The non-null `float64` column `name`, bit-exact.
    pub fn f64_column(&self, name: &str) -> Result<Vec<f64>, OutputError> {
        let arrays = self.arrays(name, "float64", |t| *t == DataType::Float64)?;
        self.refuse_nulls(name, &arrays)?;
        Ok(arrays
            .iter()
            .flat_map(|array| array.as_primitive::<Float64Type>().values().iter().copied())
            .collect())
    }

    /// The `float64` column `name`, nullable or not, with nulls as `None`.
    pub fn opt_f64_column(&self, name: &str) -> Result<Vec<Option<f64>>, OutputError> {
        let arrays = self.arrays(name, "float64", |t| *t == DataType::Float64)?;
        Ok(arrays
            .iter()
            .flat_map(|array| array.as_primitive::<Float64Type>().iter())
            .collect())
    }

    /// The non-null `int64` column `name`.
    pub fn i64_column(&self, name: &str) -> Result<Vec<i64>, OutputError> {
        let arrays = self.arrays(name, "int64", |t| *t == DataType::Int64)?;
        self.refuse_nulls(name, &arrays)?;
        Ok(arrays
            .iter()
            .flat_map(|array| array.as_primitive::<Int64Type>().values().iter().copied())
            .collect())
    }

    /// The `int64` column `name`, nullable or not, with nulls as `None`.
    pub fn opt_i64_column(&self, name: &str) -> Result<Vec<Option<i64>>, OutputError> {
        let arrays = self.arrays(name, "int64", |t| *t == DataType::Int64)?;
        Ok(arrays
            .iter()
            .flat_map(|array| array.as_primitive::<Int64Type>().iter())
            .collect())
    }

    /// The non-null `bool` column `name`.
    pub fn bool_column(&self, name: &str) -> Result<Vec<bool>, OutputError> {
        let arrays = self.arrays(name, "bool", |t| *t == DataType::Boolean)?;
        self.refuse_nulls(name, &arrays)?;
        Ok(arrays
            .iter()
            .flat_map(|array| array.as_boolean().values().iter())
            .collect())
    }

    /// The non-null `utf8` column `name`.
    pub fn utf8_column(&self, name: &str) -> Result<Vec<String>, OutputError> {
        let arrays = self.arrays(name, "utf8", |t| *t == DataType::Utf8)?;
        self.refuse_nulls(name, &arrays)?;
        Ok(arrays
            .iter()
            .flat_map(|array| array.as_string::<i32>().iter())
            .map(|value| value.unwrap_or_default().to_owned())
            .collect())
    }

    /// The nullable `utf8` column `name`, nulls as `None`.
    pub fn opt_utf8_column(&self, name: &str) -> Result<Vec<Option<String>>, OutputError> {
        let arrays = self.arrays(name, "utf8", |t| *t == DataType::Utf8)?;
        Ok(arrays
            .iter()
            .flat_map(|array| array.as_string::<i32>().iter())
            .map(|value| value.map(str::to_owned))
            .collect())
    }

    /// The non-null `list<float64>` column `name`, one vector per row (list index = tooth).
    pub fn list_f64_column(&self, name: &str) -> Result<Vec<Vec<f64>>, OutputError> {
        let arrays = self.arrays(name, "list<float64>", is_list_f64)?;
        self.refuse_nulls(name, &arrays)?;
        let lists: Vec<&ListArray> = arrays.iter().map(|array| array.as_list::<i32>()).collect();
        let items: Vec<ArrayRef> = lists.iter().map(|list| list.values().clone()).collect();
        self.refuse_nulls(name, &items)?;
        Ok(lists
            .iter()
            .flat_map(|list| list.iter())
            .map(|row| {
                row.map(|items| items.as_primitive::<Float64Type>().values().to_vec())
                    .unwrap_or_default()
            })
            .collect())
    }

    /// The position of column `name` in the schema.
    fn column_index(&self, name: &str) -> Result<usize, OutputError> {
        self.schema.index_of(name).map_err(|_| OutputError::MissingColumn {
            column: name.to_owned(),
            path: self.path.clone(),
        })
    }

    /// Column `name`'s arrays, one per batch, after checking its type with `accepts`.
    fn arrays(
        &self,
        name: &str,
        expected: &'static str,
        accepts: fn(&DataType) -> bool,
    ) -> Result<Vec<ArrayRef>, OutputError> {
        let index = self.column_index(name)?;
        let found = self.schema.field(index).data_type();
        if !accepts(found) {
            return Err(OutputError::WrongType {
                column: name.to_owned(),
                expected,
                found: found.clone(),
                path: self.path.clone(),
            });
        }
        Ok(self.batches.iter().map(|batch| batch.column(index).clone()).collect())
    }

    /// Fails if any of `arrays` (column `name`, or its list items) holds a null.
    fn refuse_nulls(&self, name: &str, arrays: &[ArrayRef]) -> Result<(), OutputError> {
        if arrays.iter().any(|array| array.null_count() > 0) {
            return Err(OutputError::UnexpectedNull {
                column: name.to_owned(),
                path: self.path.clone(),
            });
        }
        Ok(())
    }
}

/// Whether `data_type` is `list<float64>`, whatever its item field is named.
fn is_list_f64(data_type: &DataType) -> bool {
    matches!(data_type, DataType::List(item) if *item.data_type() == DataType::Float64)
}

/// Reads the whole Parquet file at `path`: every column, every row group.
pub fn read_table(path: &Path) -> Result<ReadTable, OutputError> {
    read(path, None)
}

/// Reads only the `float64` column `name` of the Parquet file at `path` (a projection: the
/// other columns are not decoded), with nulls as `None`.
pub fn read_column_f64_opt(path: &Path, name: &str) -> Result<Vec<Option<f64>>, OutputError> {
    read_column(path, name)?.opt_f64_column(name)
}

/// The column names of the Parquet file at `path`, in file order (read from its footer).
pub fn column_names(path: &Path) -> Result<Vec<String>, OutputError> {
    let file = File::open(path).map_err(|source| OutputError::Io {
        action: "open",
        path: path.to_owned(),
        source,
    })?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| parquet_error(path, e))?;
    Ok(builder.schema().fields().iter().map(|f| f.name().clone()).collect())
}

/// Reads only column `name` (any type) of the Parquet file at `path`, with the file's
/// metadata: summaries of large studies read their columns one at a time.
pub fn read_column(path: &Path, name: &str) -> Result<ReadTable, OutputError> {
    read(path, Some(name))
}

/// Reads only column `name` of the Parquet file at `path`, with the file's metadata, after
/// decoding every column of every row group, one batch at a time (so memory stays that of a
/// batch): proof that the whole file reads back, not only the columns a summary needs.
pub fn read_column_decoding_all(path: &Path, name: &str) -> Result<ReadTable, OutputError> {
    let file = File::open(path).map_err(|source| OutputError::Io {
        action: "open",
        path: path.to_owned(),
        source,
    })?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| parquet_error(path, e))?;
    let metadata = key_value_metadata(builder.metadata().file_metadata().key_value_metadata());
    let num_row_groups = builder.metadata().num_row_groups();
    let index = builder
        .schema()
        .index_of(name)
        .map_err(|_| OutputError::MissingColumn {
            column: name.to_owned(),
            path: path.to_owned(),
        })?;
    let arrow_error = |source| OutputError::Arrow {
        path: path.to_owned(),
        source,
    };
    let schema = Arc::new(builder.schema().project(&[index]).map_err(arrow_error)?);
    let mut batches = Vec::new();
    for batch in builder.build().map_err(|e| parquet_error(path, e))? {
        batches.push(batch.map_err(arrow_error)?.project(&[index]).map_err(arrow_error)?);
    }
    Ok(ReadTable {
        path: path.to_owned(),
        schema,
        metadata,
        num_row_groups,
        batches,
    })
}

/// Reads the file at `path`: all columns, or only column `only` when given.
fn read(path: &Path, only: Option<&str>) -> Result<ReadTable, OutputError> {
    let file = File::open(path).map_err(|source| OutputError::Io {
        action: "open",
        path: path.to_owned(),
        source,
    })?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| parquet_error(path, e))?;
    let metadata = key_value_metadata(builder.metadata().file_metadata().key_value_metadata());
    let num_row_groups = builder.metadata().num_row_groups();
    let (builder, schema) = match only {
        Some(name) => project(builder, name, path)?,
        None => {
            let schema = builder.schema().clone();
            (builder, schema)
        }
    };
    let batches = builder
        .build()
        .map_err(|e| parquet_error(path, e))?
        .collect::<Result<Vec<_>, _>>()
        .map_err(|source| OutputError::Arrow {
            path: path.to_owned(),
            source,
        })?;
    Ok(ReadTable {
        path: path.to_owned(),
        schema,
        metadata,
        num_row_groups,
        batches,
    })
}

/// `builder` restricted to the top-level column `name`, and the schema it will yield.
fn project(
    builder: ParquetRecordBatchReaderBuilder<File>,
    name: &str,
    path: &Path,
) -> Result<(ParquetRecordBatchReaderBuilder<File>, SchemaRef), OutputError> {
    let index = builder
        .schema()
        .index_of(name)
        .map_err(|_| OutputError::MissingColumn {
            column: name.to_owned(),
            path: path.to_owned(),
        })?;
    let schema = builder
        .schema()
        .project(&[index])
        .map_err(|source| OutputError::Arrow {
            path: path.to_owned(),
            source,
        })?;
    let mask = ProjectionMask::roots(builder.parquet_schema(), [index]);
    Ok((builder.with_projection(mask), Arc::new(schema)))
}

/// The footer's key-value pairs, without the Arrow schema entry.
fn key_value_metadata(key_values: Option<&Vec<KeyValue>>) -> BTreeMap<String, String> {
    key_values
        .into_iter()
        .flatten()
        .filter(|key_value| key_value.key != ARROW_SCHEMA_META_KEY)
        .map(|key_value| {
            let value = key_value.value.clone().unwrap_or_default();
            (key_value.key.clone(), value)
        })
        .collect()
}
