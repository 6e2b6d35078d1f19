//! One output table, streamed row by row as CSV or as Parquet (`output.format`).
//!
//! A table has fixed columns ([`Column`]: a name, a [`Kind`], the CSV decimals). A sink hands
//! each row as a slice of [`Cell`]s; the CSV backend formats them exactly as the CSV sinks
//! always have (times as the frame's own text, states with 6 decimals, metrics with 9,
//! `path.csv`'s shortest round-trip form), the Parquet backend appends them to Arrow column
//! builders and writes a row group every [`ROW_GROUP_ROWS`] rows: the same columns, the same
//! names, full `f64` precision, empty CSV cells as nulls. Either way the file is written under
//! a temporary name and renamed into place by [`TableFile::commit`].

use super::SinkError;
use crate::format::push_fixed;
use crate::output::AtomicFile;
use arrow_array::builder::{Float64Builder, StringBuilder, UInt64Builder};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use serde::{Deserialize, Serialize};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Rows buffered before a Parquet row group is written.
pub const ROW_GROUP_ROWS: usize = 1 << 16;

/// `output.format`: how the tables are written.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TableFormat {
    /// `name.csv`, text (default).
    #[default]
    Csv,
    /// `name.parquet`, Apache Parquet (snappy), readable by pandas, polars, pyarrow.
    Parquet,
}

impl TableFormat {
    /// The file name of table `stem` (`leaders` → `leaders.csv` / `leaders.parquet`).
    pub fn file_name(self, stem: &str) -> String {
        match self {
            TableFormat::Csv => format!("{stem}.csv"),
            TableFormat::Parquet => format!("{stem}.parquet"),
        }
    }
}

/// A column's type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A time, seconds: the frame's own text in CSV, `f64` in Parquet.
    Time,
    /// `f64` with the given CSV decimals ([`SHORTEST`]: the shortest round-trip form).
    Float(usize),
    /// `f64` or empty (CSV) / null (Parquet).
    OptFloat(usize),
    /// An unsigned integer.
    UInt,
    /// Text (no commas or line breaks in what the program writes).
    Text,
}

/// CSV decimals meaning "the shortest form that reads back exactly" (`path.csv`).
pub const SHORTEST: usize = usize::MAX;

/// One column: its name (the CSV header's and the Parquet field's) and type.
#[derive(Clone, Copy, Debug)]
pub struct Column {
    /// The name.
    pub name: &'static str,
    /// The type.
    pub kind: Kind,
}

/// One value of a row, in column order.
#[derive(Clone, Copy, Debug)]
pub enum Cell<'a> {
    /// A time: its text (CSV) and value (Parquet).
    Time(&'a str, f64),
    /// A float.
    Float(f64),
    /// A float or nothing.
    OptFloat(Option<f64>),
    /// An unsigned integer.
    UInt(u64),
    /// Text.
    Text(&'a str),
}

enum Builder {
    Float(Float64Builder),
    UInt(UInt64Builder),
    Text(StringBuilder),
}

enum Backend {
    Csv { file: AtomicFile, line: String },
    Parquet { writer: Box<ArrowWriter<AtomicFile>>, builders: Vec<Builder>, rows: usize, schema: SchemaRef },
}

/// A table being written into a run folder.
pub struct TableFile {
    path: PathBuf,
    columns: &'static [Column],
    format: TableFormat,
    backend: Option<Backend>,
}

impl std::fmt::Debug for TableFile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TableFile").field("path", &self.path).field("format", &self.format).finish_non_exhaustive()
    }
}

impl TableFile {
    /// Table `stem` in `dir` with `columns`, in `format` (nothing is created before
    /// [`TableFile::open`]).
    pub fn new(dir: &Path, stem: &str, format: TableFormat, columns: &'static [Column]) -> Self {
        Self { path: dir.join(format.file_name(stem)), columns, format, backend: None }
    }

    /// The file's final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The file's name (`leaders.csv`, …).
    pub fn file_name(&self) -> &str {
        self.path.file_name().and_then(|n| n.to_str()).unwrap_or("table")
    }

    /// Creates the temporary file and writes the header (CSV) or starts the Parquet writer.
    pub fn open(&mut self) -> Result<(), SinkError> {
        let mut file = AtomicFile::create(&self.path)?;
        self.backend = Some(match self.format {
            TableFormat::Csv => {
                let header: Vec<&str> = self.columns.iter().map(|c| c.name).collect();
                writeln!(file.writer(), "{}", header.join(",")).map_err(|e| file.error(e))?;
                Backend::Csv { file, line: String::with_capacity(256) }
            }
            TableFormat::Parquet => {
                let fields: Vec<Field> = self
                    .columns
                    .iter()
                    .map(|c| match c.kind {
                        Kind::Time | Kind::Float(_) => Field::new(c.name, DataType::Float64, false),
                        Kind::OptFloat(_) => Field::new(c.name, DataType::Float64, true),
                        Kind::UInt => Field::new(c.name, DataType::UInt64, false),
                        Kind::Text => Field::new(c.name, DataType::Utf8, false),
                    })
                    .collect();
                let schema = Arc::new(Schema::new(fields));
                let props = WriterProperties::builder()
                    .set_compression(Compression::SNAPPY)
                    .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
                    .build();
                let writer = ArrowWriter::try_new(file, schema.clone(), Some(props)).map_err(|e| self.error(e))?;
                Backend::Parquet { writer: Box::new(writer), builders: self.builders(), rows: 0, schema }
            }
        });
        Ok(())
    }

    fn builders(&self) -> Vec<Builder> {
        self.columns
            .iter()
            .map(|c| match c.kind {
                Kind::Time | Kind::Float(_) | Kind::OptFloat(_) => Builder::Float(Float64Builder::new()),
                Kind::UInt => Builder::UInt(UInt64Builder::new()),
                Kind::Text => Builder::Text(StringBuilder::new()),
            })
            .collect()
    }

    fn error(&self, e: impl std::fmt::Display) -> SinkError {
        format!("{}: writing Parquet: {e}", self.path.display()).into()
    }

    /// Appends one row; `cells` in column order, of the columns' kinds.
    pub fn row(&mut self, cells: &[Cell<'_>]) -> Result<(), SinkError> {
        debug_assert_eq!(cells.len(), self.columns.len());
        let columns = self.columns;
        let flush = match self.backend.as_mut() {
            None => return Err(format!("{} written before the run began", self.path.display()).into()),
            Some(Backend::Csv { file, line }) => {
                line.clear();
                for (k, (cell, column)) in cells.iter().zip(columns).enumerate() {
                    if k > 0 {
                        line.push(',');
                    }
                    push_csv(line, cell, column.kind);
                }
                line.push('\n');
                file.writer().write_all(line.as_bytes()).map_err(|e| file.error(e))?;
                false
            }
            Some(Backend::Parquet { builders, rows, .. }) => {
                for (cell, builder) in cells.iter().zip(builders.iter_mut()) {
                    match (cell, builder) {
                        (Cell::Time(_, x) | Cell::Float(x), Builder::Float(b)) => b.append_value(*x),
                        (Cell::OptFloat(x), Builder::Float(b)) => b.append_option(*x),
                        (Cell::UInt(x), Builder::UInt(b)) => b.append_value(*x),
                        (Cell::Text(s), Builder::Text(b)) => b.append_value(s),
                        (cell, _) => return Err(format!("cell {cell:?} does not fit its column").into()),
                    }
                }
                *rows += 1;
                *rows >= ROW_GROUP_ROWS
            }
        };
        if flush { self.flush() } else { Ok(()) }
    }

    /// Writes the buffered Parquet rows as a row group.
    fn flush(&mut self) -> Result<(), SinkError> {
        let Some(Backend::Parquet { writer, builders, rows, schema }) = self.backend.as_mut() else { return Ok(()) };
        if *rows == 0 {
            return Ok(());
        }
        let arrays: Vec<ArrayRef> = builders
            .iter_mut()
            .map(|b| -> ArrayRef {
                match b {
                    Builder::Float(b) => Arc::new(b.finish()),
                    Builder::UInt(b) => Arc::new(b.finish()),
                    Builder::Text(b) => Arc::new(b.finish()),
                }
            })
            .collect();
        *rows = 0;
        let batch = RecordBatch::try_new(schema.clone(), arrays);
        let result = batch.map_err(|e| e.to_string()).and_then(|b| writer.write(&b).map_err(|e| e.to_string()));
        result.map_err(|e| self.error(e))
    }

    /// Finishes the file and renames it into place (nothing when it was never opened).
    pub fn commit(&mut self) -> Result<Vec<PathBuf>, SinkError> {
        self.flush()?;
        match self.backend.take() {
            None => Ok(Vec::new()),
            Some(Backend::Csv { file, .. }) => Ok(vec![file.commit()?]),
            Some(Backend::Parquet { writer, .. }) => {
                let file = writer.into_inner().map_err(|e| self.error(e))?;
                Ok(vec![file.commit()?])
            }
        }
    }
}

fn push_csv(line: &mut String, cell: &Cell<'_>, kind: Kind) {
    match (cell, kind) {
        (Cell::Time(text, _), _) => line.push_str(text),
        (Cell::Float(x), Kind::Float(d) | Kind::OptFloat(d))
        | (Cell::OptFloat(Some(x)), Kind::OptFloat(d) | Kind::Float(d)) => {
            if d == SHORTEST {
                if *x == 0.0 {
                    line.push('0');
                } else {
                    use std::fmt::Write as _;
                    let _ = write!(line, "{x}");
                }
            } else {
                push_fixed(line, *x, d);
            }
        }
        (Cell::Float(x), _) => push_fixed(line, *x, crate::format::STATE_DECIMALS),
        (Cell::OptFloat(_), _) => {}
        (Cell::UInt(x), _) => line.push_str(itoa::Buffer::new().format(*x)),
        (Cell::Text(s), _) => line.push_str(s),
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.writer().write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.writer().flush()
    }
}

/// Reads a table a run wrote, in either format, as named columns of text cells: what a test,
/// `herd render` or a batch needs to look at one without caring how it was written. CSV cells
/// are as written; Parquet values are formatted with Rust's shortest round-trip form (nulls:
/// empty).
pub fn read_table(path: &Path) -> Result<(Vec<String>, Vec<Vec<String>>), SinkError> {
    let is_parquet = path.extension().is_some_and(|e| e == "parquet");
    if !is_parquet {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut lines = text.lines();
        let header = lines.next().ok_or_else(|| format!("{}: empty file", path.display()))?;
        let names = header.split(',').map(str::to_owned).collect();
        let rows = lines.map(|l| l.split(',').map(str::to_owned).collect()).collect();
        return Ok((names, rows));
    }
    use arrow_array::{Array, Float64Array, StringArray, UInt64Array};
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let bad = |e: &dyn std::fmt::Display| format!("{}: reading Parquet: {e}", path.display());
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| bad(&e))?;
    let names: Vec<String> = builder.schema().fields().iter().map(|f| f.name().clone()).collect();
    let reader = builder.build().map_err(|e| bad(&e))?;
    let mut rows: Vec<Vec<String>> = Vec::new();
    for batch in reader {
        let batch = batch.map_err(|e| bad(&e))?;
        let start = rows.len();
        rows.extend((0..batch.num_rows()).map(|_| Vec::with_capacity(names.len())));
        for column in batch.columns() {
            let any = column.as_any();
            for (i, row) in rows[start..].iter_mut().enumerate() {
                let cell = if column.is_null(i) {
                    String::new()
                } else if let Some(a) = any.downcast_ref::<Float64Array>() {
                    let x = a.value(i);
                    if x == 0.0 { "0".to_owned() } else { format!("{x}") }
                } else if let Some(a) = any.downcast_ref::<UInt64Array>() {
                    a.value(i).to_string()
                } else if let Some(a) = any.downcast_ref::<StringArray>() {
                    a.value(i).to_owned()
                } else {
                    return Err(format!("{}: unexpected column type {}", path.display(), column.data_type()).into());
                };
                row.push(cell);
            }
        }
    }
    Ok((names, rows))
}
