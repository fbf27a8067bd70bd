//! Columnar outputs: a run's time series as Apache Parquet (`timeseries.parquet`), with the
//! columns of `timeseries.csv` (`echelon_sim::record::COLUMNS`), the same rows (the scenario's
//! `[record]`), and the same values, bit for bit.
//!
//! Every column is a required DOUBLE but `agent` (INT64), Snappy-compressed, in row groups of
//! [`ROW_GROUP`] rows; pandas, polars, DuckDB and Arrow read it as they are. A leaf crate: the
//! `parquet` dependency (without Arrow) stays out of the engine.

use echelon_scenario::scenario::RecordParams;
use echelon_sim::engine::{Frame, Observer};
use echelon_sim::record::{RowSelector, COLUMNS};
use parquet::basic::Compression;
use parquet::data_type::{DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::parser::parse_message_type;
use std::io::{self, Write};
use std::sync::Arc;

/// Rows per row group: about 20 MB of values in memory at once.
pub const ROW_GROUP: usize = 1 << 16;

/// The Parquet schema of the time series: `t`, `agent`, then every CSV column.
pub fn schema() -> String {
    let mut s =
        String::from("message timeseries {\n  REQUIRED DOUBLE t;\n  REQUIRED INT64 agent;\n");
    for (name, _) in COLUMNS {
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
        let group = rows.max(1);
        let schema = Arc::new(parse_message_type(&schema()).map_err(io_error)?);
        let props = Arc::new(
            WriterProperties::builder()
                .set_compression(Compression::SNAPPY)
                .set_created_by(format!("echelon {}", env!("CARGO_PKG_VERSION")))
                .build(),
        );
        let writer = SerializedFileWriter::new(out, schema, props).map_err(io_error)?;
        Ok(Self {
            writer: Some(writer),
            selector: RowSelector::new(filter),
            t: Vec::with_capacity(group),
            agent: Vec::with_capacity(group),
            columns: COLUMNS.iter().map(|_| Vec::with_capacity(group)).collect(),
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
            for (column, (_, value)) in self.columns.iter_mut().zip(COLUMNS) {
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
}
