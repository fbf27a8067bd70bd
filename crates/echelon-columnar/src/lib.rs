//! Columnar outputs: a run's time series as Apache Parquet (`timeseries.parquet`), with the
//! columns of `timeseries.csv` (`echelon_sim::record::COLUMNS`), the same rows (the scenario's
//! `[record]`), and the same values, bit for bit; and a campaign's results table
//! ([`write_table`]).
//!
//! Every column is a required DOUBLE but `agent` (INT64), Snappy-compressed, in row groups of
//! [`ROW_GROUP`] rows; pandas, polars, DuckDB and Arrow read it as they are. A leaf crate: the
//! `parquet` dependency (without Arrow) stays out of the engine.

use echelon_campaign::table::{ColumnData, Table};
use echelon_scenario::scenario::RecordParams;
use echelon_sim::engine::{Frame, Observer};
use echelon_sim::record::{Column, RowSelector, COLUMNS};
use parquet::basic::{Compression, ConvertedType, Encoding, Repetition, Type as PhysicalType};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::parser::parse_message_type;
use parquet::schema::types::{ColumnPath, Type};
use std::io::{self, Write};
use std::sync::Arc;

/// Rows per row group: about 20 MB of values in memory at once.
pub const ROW_GROUP: usize = 1 << 16;

/// The Parquet schema of a time series of `columns`: `t`, `agent`, then every column.
pub fn schema(columns: &[Column]) -> String {
    let mut s =
        String::from("message timeseries {\n  REQUIRED DOUBLE t;\n  REQUIRED INT64 agent;\n");
    for (name, _) in columns {
        s.push_str(&format!("  REQUIRED DOUBLE {name};\n"));
    }
    s.push('}');
    s
}

fn io_error(e: parquet::errors::ParquetError) -> io::Error {
    io::Error::other(e)
}

/// Writes frames as Parquet to any writer. An I/O error stops writing and is reported by
/// `finish`.
pub struct ParquetRecorder<W: Write + Send> {
    writer: Option<SerializedFileWriter<W>>,
    columns_of: Vec<Column>,
    selector: RowSelector,
    t: Vec<f64>,
    agent: Vec<i64>,
    columns: Vec<Vec<f64>>,
    error: Option<io::Error>,
    rows: u64,
    group: usize,
}

impl<W: Write + Send> ParquetRecorder<W> {
    /// A recorder writing to `out` the rows `filter` keeps, in row groups of [`ROW_GROUP`].
    pub fn new(out: W, filter: RecordParams) -> io::Result<Self> {
        Self::with_row_group(out, filter, ROW_GROUP)
    }

    /// [`ParquetRecorder::new`] with row groups of `rows` rows (at least 1).
    pub fn with_row_group(out: W, filter: RecordParams, rows: usize) -> io::Result<Self> {
        Self::with_columns(out, filter, COLUMNS.to_vec(), rows)
    }

    /// A recorder of `columns` (`echelon_sim::record::columns_for`), row groups of `rows`.
    pub fn with_columns(
        out: W,
        filter: RecordParams,
        columns: Vec<Column>,
        rows: usize,
    ) -> io::Result<Self> {
        let group = rows.max(1);
        let schema = Arc::new(parse_message_type(&schema(&columns)).map_err(io_error)?);
        let writer = SerializedFileWriter::new(out, schema, series_properties(&columns))
            .map_err(io_error)?;
        Ok(Self {
            writer: Some(writer),
            selector: RowSelector::new(filter),
            t: Vec::with_capacity(group),
            agent: Vec::with_capacity(group),
            columns: columns.iter().map(|_| Vec::with_capacity(group)).collect(),
            columns_of: columns,
            error: None,
            rows: 0,
            group,
        })
    }

    /// Number of data rows written (or buffered to be).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Writes the buffered rows as one row group.
    fn flush_group(&mut self) -> io::Result<()> {
        if self.t.is_empty() {
            return Ok(());
        }
        let Some(writer) = self.writer.as_mut() else {
            return Ok(());
        };
        let mut group = writer.next_row_group().map_err(io_error)?;
        let mut index = 0;
        while let Some(mut column) = group.next_column().map_err(io_error)? {
            match index {
                0 => column
                    .typed::<DoubleType>()
                    .write_batch(&self.t, None, None),
                1 => column
                    .typed::<Int64Type>()
                    .write_batch(&self.agent, None, None),
                k => column
                    .typed::<DoubleType>()
                    .write_batch(&self.columns[k - 2], None, None),
            }
            .map_err(io_error)?;
            column.close().map_err(io_error)?;
            index += 1;
        }
        group.close().map_err(io_error)?;
        self.t.clear();
        self.agent.clear();
        for c in &mut self.columns {
            c.clear();
        }
        Ok(())
    }

    fn record(&mut self, frame: &Frame<'_>) -> io::Result<()> {
        let Some(selected) = self.selector.rows(frame) else {
            return Ok(());
        };
        let selected = selected.to_vec();
        for i in selected {
            let a = &frame.agents[i];
            self.t.push(frame.t);
            self.agent.push(a.id as i64);
            for (column, (_, value)) in self.columns.iter_mut().zip(&self.columns_of) {
                column.push(value(a));
            }
            self.rows += 1;
            if self.t.len() >= self.group {
                self.flush_group()?;
            }
        }
        Ok(())
    }

    /// Writes the last row group and the footer, and returns the writer, or the first I/O
    /// error met.
    pub fn finish(mut self) -> io::Result<W> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.flush_group()?;
        let writer = self
            .writer
            .take()
            .ok_or_else(|| io::Error::other("the Parquet writer is gone"))?;
        let mut out = writer.into_inner().map_err(io_error)?;
        out.flush()?;
        Ok(out)
    }
}

impl<W: Write + Send> Observer for ParquetRecorder<W> {
    fn observe(&mut self, frame: &Frame<'_>) {
        if self.error.is_none() {
            if let Err(e) = self.record(frame) {
                self.error = Some(e);
            }
        }
    }

    fn watch(&self) -> echelon_sim::engine::Watched {
        self.selector.watch()
    }
}

/// Writer properties of every file: Snappy, and echelon as the creator.
fn properties() -> Arc<WriterProperties> {
    Arc::new(
        WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_created_by(format!("echelon {}", env!("CARGO_PKG_VERSION")))
            .build(),
    )
}

/// Writer properties of a time series: [`properties`], and the state columns (every column
/// but `t` and `agent`) byte-stream-split without a dictionary. A state changes a little from
/// step to step, so splitting each double's bytes into their own streams puts the slowly
/// changing sign, exponent and leading mantissa bytes together, where Snappy finds runs:
/// measured on a 1000-agent, 10 s run recording every step, 186 MB against 262 MB with the
/// default (dictionary, then plain) encoding (docs/performance.md).
fn series_properties(columns: &[Column]) -> Arc<WriterProperties> {
    let mut builder = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_created_by(format!("echelon {}", env!("CARGO_PKG_VERSION")));
    for c in columns {
        let path = ColumnPath::from(c.0);
        builder = builder
            .set_column_dictionary_enabled(path.clone(), false)
            .set_column_encoding(path, Encoding::BYTE_STREAM_SPLIT);
    }
    Arc::new(builder.build())
}

/// The Parquet type of a table column: unsigned and signed INT64, optional DOUBLE, optional
/// UTF-8 text.
fn column_type(name: &str, data: &ColumnData) -> Result<Type, parquet::errors::ParquetError> {
    let (physical, repetition, converted) = match data {
        ColumnData::U64(_) => (
            PhysicalType::INT64,
            Repetition::REQUIRED,
            ConvertedType::UINT_64,
        ),
        ColumnData::I64(_) => (
            PhysicalType::INT64,
            Repetition::REQUIRED,
            ConvertedType::NONE,
        ),
        ColumnData::F64(_) => (
            PhysicalType::DOUBLE,
            Repetition::OPTIONAL,
            ConvertedType::NONE,
        ),
        ColumnData::Str(_) => (
            PhysicalType::BYTE_ARRAY,
            Repetition::OPTIONAL,
            ConvertedType::UTF8,
        ),
    };
    Type::primitive_type_builder(name, physical)
        .with_repetition(repetition)
        .with_converted_type(converted)
        .build()
}

/// The present values of an optional column and its definition levels (1 present, 0 not).
fn optional<T: Clone>(values: &[Option<T>]) -> (Vec<T>, Vec<i16>) {
    let present = values.iter().flatten().cloned().collect();
    let levels = values.iter().map(|v| i16::from(v.is_some())).collect();
    (present, levels)
}

/// Writes `table` to `out` as one Parquet file (one row group) and returns the writer.
pub fn write_table<W: Write + Send>(table: &Table, out: W) -> io::Result<W> {
    let fields = table
        .columns
        .iter()
        .map(|c| column_type(&c.name, &c.data).map(Arc::new))
        .collect::<Result<Vec<_>, _>>()
        .map_err(io_error)?;
    let schema = Type::group_type_builder("campaign")
        .with_fields(fields)
        .build()
        .map_err(io_error)?;
    let mut writer =
        SerializedFileWriter::new(out, Arc::new(schema), properties()).map_err(io_error)?;
    let mut group = writer.next_row_group().map_err(io_error)?;
    let mut columns = table.columns.iter();
    while let Some(mut writer) = group.next_column().map_err(io_error)? {
        let Some(column) = columns.next() else {
            return Err(io::Error::other(
                "the Parquet schema has more columns than the table",
            ));
        };
        match &column.data {
            ColumnData::U64(v) => {
                // UINT_64 is stored in INT64's bits.
                let bits: Vec<i64> = v
                    .iter()
                    .map(|&x| i64::from_ne_bytes(x.to_ne_bytes()))
                    .collect();
                writer.typed::<Int64Type>().write_batch(&bits, None, None)
            }
            ColumnData::I64(v) => writer.typed::<Int64Type>().write_batch(v, None, None),
            ColumnData::F64(v) => {
                let (present, levels) = optional(v);
                writer
                    .typed::<DoubleType>()
                    .write_batch(&present, Some(&levels), None)
            }
            ColumnData::Str(v) => {
                let (present, levels) = optional(v);
                let bytes: Vec<ByteArray> = present
                    .iter()
                    .map(|s| ByteArray::from(s.as_str()))
                    .collect();
                writer
                    .typed::<ByteArrayType>()
                    .write_batch(&bytes, Some(&levels), None)
            }
        }
        .map_err(io_error)?;
        writer.close().map_err(io_error)?;
    }
    group.close().map_err(io_error)?;
    writer.into_inner().map_err(io_error)
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_scenario::scenario::Scenario;
    use echelon_sim::engine::Parallelism;
    use echelon_sim::record::CsvRecorder;
    use echelon_sim::session::run_observed;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;

    /// The values of a Parquet file, row by row (t, agent, then the columns).
    fn read_back(bytes: Vec<u8>) -> (Vec<String>, Vec<Vec<f64>>, usize) {
        let path =
            std::env::temp_dir().join(format!("echelon-columnar-{}.parquet", std::process::id()));
        std::fs::write(&path, bytes).unwrap();
        let reader = SerializedFileReader::new(std::fs::File::open(&path).unwrap()).unwrap();
        let groups = reader.metadata().num_row_groups();
        let names = reader
            .metadata()
            .file_metadata()
            .schema_descr()
            .columns()
            .iter()
            .map(|c| c.name().to_string())
            .collect();
        let rows = reader
            .get_row_iter(None)
            .unwrap()
            .map(|row| {
                row.unwrap()
                    .get_column_iter()
                    .map(|(_, f)| match f {
                        Field::Double(x) => *x,
                        Field::Long(n) => *n as f64,
                        other => panic!("unexpected {other:?}"),
                    })
                    .collect()
            })
            .collect();
        let _ = std::fs::remove_file(&path);
        (names, rows, groups)
    }

    /// The Parquet file holds exactly the CSV's header and values, bit for bit (the CSV's
    /// shortest round-trip decimals parse back to the same doubles), across several row groups
    /// and with a `[record]` that skips steps and agents.
    #[test]
    fn parquet_holds_the_csvs_rows_bit_for_bit() {
        let mut s = Scenario::paper();
        s.time.horizon = 30.0;
        let v = s.validated().unwrap();
        for filter in [
            RecordParams::default(),
            RecordParams {
                every: 7,
                agents: vec![3, 1],
                ..RecordParams::default()
            },
        ] {
            let mut csv = CsvRecorder::new(Vec::new(), filter.clone());
            let mut pq = ParquetRecorder::with_row_group(Vec::new(), filter.clone(), 1000).unwrap();
            run_observed(
                &v,
                Parallelism::Serial,
                &mut [&mut csv, &mut pq],
                &mut |_, _| {},
            )
            .unwrap();
            assert_eq!(csv.rows(), pq.rows());
            let rows = pq.rows();
            let text = String::from_utf8(csv.finish().unwrap()).unwrap();
            let (names, values, groups) = read_back(pq.finish().unwrap());
            let mut lines = text.lines();
            assert_eq!(names.join(","), lines.next().unwrap(), "the columns");
            assert_eq!(values.len() as u64, rows);
            assert_eq!(groups, (rows as usize).div_ceil(1000), "row groups");
            for (line, row) in lines.zip(&values) {
                let csv_row: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
                assert_eq!(csv_row.len(), row.len());
                for (a, b) in csv_row.iter().zip(row) {
                    assert_eq!(a.to_bits(), b.to_bits(), "{line}");
                }
            }
        }
    }

    /// A table written as Parquet reads back with its names, types, missing values and text.
    #[test]
    fn a_table_reads_back_whole() {
        use echelon_campaign::table::Column;
        let table = Table {
            columns: vec![
                Column {
                    name: "run".into(),
                    data: ColumnData::U64(vec![0, u64::MAX]),
                },
                Column {
                    name: "agent".into(),
                    data: ColumnData::I64(vec![0, 3]),
                },
                Column {
                    name: "value.controller".into(),
                    data: ColumnData::Str(vec![Some("a,b".into()), None]),
                },
                Column {
                    name: "settle.y".into(),
                    data: ColumnData::F64(vec![None, Some(1.5)]),
                },
            ],
        };
        let bytes = write_table(&table, Vec::new()).unwrap();
        let path =
            std::env::temp_dir().join(format!("echelon-table-{}.parquet", std::process::id()));
        std::fs::write(&path, bytes).unwrap();
        let reader = SerializedFileReader::new(std::fs::File::open(&path).unwrap()).unwrap();
        let rows: Vec<String> = reader
            .get_row_iter(None)
            .unwrap()
            .map(|r| r.unwrap().to_string())
            .collect();
        let _ = std::fs::remove_file(&path);
        assert_eq!(
            rows,
            [
                "{run: 0, agent: 0, value.controller: \"a,b\", settle.y: null}",
                &format!(
                    "{{run: {}, agent: 3, value.controller: null, settle.y: 1.5}}",
                    u64::MAX
                ),
            ]
        );
    }
}
