//! `sweep.parquet`: the table in one row group, through the `parquet`
//! crate's own column writers and record reader (no Arrow: see
//! Cargo.toml). `index` INT64, `status` and `reason` UTF8 strings, every
//! other column a DOUBLE; `reason`, `time_reached` and the figures are
//! optional (null where the row has no value), parameters required.

use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use parquet::basic::{LogicalType, Repetition, Type as PhysicalType};
use parquet::column::writer::ColumnWriter;
use parquet::data_type::ByteArray;
use parquet::file::reader::FileReader;
use parquet::file::serialized_reader::SerializedFileReader;
use parquet::file::writer::SerializedFileWriter;
use parquet::record::Field;
use parquet::schema::types::Type;

use pneutronic::Error;

use crate::row::{Row, Status};
use crate::table::{from_header, Table, FIXED_COLUMNS};

fn column(name: &str, physical: PhysicalType, optional: bool) -> parquet::errors::Result<Type> {
    let mut b = Type::primitive_type_builder(name, physical).with_repetition(if optional {
        Repetition::OPTIONAL
    } else {
        Repetition::REQUIRED
    });
    if physical == PhysicalType::BYTE_ARRAY {
        b = b.with_logical_type(Some(LogicalType::String));
    }
    b.build()
}

fn schema(table: &Table) -> parquet::errors::Result<Type> {
    let mut fields = vec![
        column("index", PhysicalType::INT64, false)?,
        column("status", PhysicalType::BYTE_ARRAY, false)?,
        column("reason", PhysicalType::BYTE_ARRAY, true)?,
        column("time_reached", PhysicalType::DOUBLE, true)?,
    ];
    for p in &table.parameters {
        fields.push(column(p, PhysicalType::DOUBLE, false)?);
    }
    for f in &table.figures {
        fields.push(column(f, PhysicalType::DOUBLE, true)?);
    }
    Type::group_type_builder("sweep")
        .with_fields(fields.into_iter().map(Arc::new).collect())
        .build()
}

/// Values and definition levels (1 present, 0 null) of an optional column.
fn levels<T: Clone>(values: impl Iterator<Item = Option<T>>) -> (Vec<T>, Vec<i16>) {
    let mut present = Vec::new();
    let mut defined = Vec::new();
    for v in values {
        defined.push(i16::from(v.is_some()));
        present.extend(v);
    }
    (present, defined)
}

impl Table {
    /// Write `path` (parquet) anew.
    pub fn write_parquet(&self, path: &Path) -> Result<(), Error> {
        self.try_write_parquet(path)
            .map_err(|e| Error::system(format!("{}: {e}", path.display())))
    }

    fn try_write_parquet(&self, path: &Path) -> parquet::errors::Result<()> {
        let file = File::create(path)?;
        let mut writer = SerializedFileWriter::new(file, Arc::new(schema(self)?), Arc::default())?;
        let mut group = writer.next_row_group()?;
        let rows = &self.rows;
        let n_params = self.parameters.len();
        let mut k = 0usize;
        while let Some(mut col) = group.next_column()? {
            match (k, col.untyped()) {
                (0, ColumnWriter::Int64ColumnWriter(w)) => {
                    let v: Vec<i64> = rows.iter().map(|r| r.index as i64).collect();
                    w.write_batch(&v, None, None)?;
                }
                (1, ColumnWriter::ByteArrayColumnWriter(w)) => {
                    let v: Vec<ByteArray> = rows
                        .iter()
                        .map(|r| ByteArray::from(r.status.name()))
                        .collect();
                    w.write_batch(&v, None, None)?;
                }
                (2, ColumnWriter::ByteArrayColumnWriter(w)) => {
                    let (v, d) = levels(
                        rows.iter()
                            .map(|r| r.reason.as_deref().map(ByteArray::from)),
                    );
                    w.write_batch(&v, Some(&d), None)?;
                }
                (3, ColumnWriter::DoubleColumnWriter(w)) => {
                    let (v, d) = levels(rows.iter().map(|r| r.time_reached));
                    w.write_batch(&v, Some(&d), None)?;
                }
                (k, ColumnWriter::DoubleColumnWriter(w)) if k < 4 + n_params => {
                    let v: Vec<f64> = rows.iter().map(|r| r.parameters[k - 4].1).collect();
                    w.write_batch(&v, None, None)?;
                }
                (k, ColumnWriter::DoubleColumnWriter(w)) => {
                    let (v, d) = levels(rows.iter().map(|r| r.figures[k - 4 - n_params].1));
                    w.write_batch(&v, Some(&d), None)?;
                }
                (k, _) => {
                    return Err(parquet::errors::ParquetError::General(format!(
                        "column {k}: unexpected type"
                    )))
                }
            }
            col.close()?;
            k += 1;
        }
        group.close()?;
        writer.close()?;
        Ok(())
    }

    /// Read a table written by [`Self::write_parquet`].
    pub fn read_parquet(path: &Path) -> Result<Table, Error> {
        Self::try_read_parquet(path).map_err(|e| Error::system(format!("{}: {e}", path.display())))
    }

    fn try_read_parquet(path: &Path) -> Result<Table, String> {
        let reader = SerializedFileReader::new(File::open(path).map_err(|e| e.to_string())?)
            .map_err(|e| e.to_string())?;
        let header: Vec<String> = reader
            .metadata()
            .file_metadata()
            .schema_descr()
            .columns()
            .iter()
            .map(|c| c.name().to_string())
            .collect();
        let mut table = from_header(&header)?;
        for record in reader.get_row_iter(None).map_err(|e| e.to_string())? {
            let record = record.map_err(|e| e.to_string())?;
            let fields: Vec<&Field> = record.get_column_iter().map(|(_, f)| f).collect();
            let real = |i: usize| -> Result<Option<f64>, String> {
                match fields.get(i) {
                    Some(Field::Double(x)) => Ok(Some(*x)),
                    Some(Field::Null) => Ok(None),
                    other => Err(format!("{}: expected a double, found {other:?}", header[i])),
                }
            };
            let text = |i: usize| -> Result<Option<String>, String> {
                match fields.get(i) {
                    Some(Field::Str(s)) => Ok(Some(s.clone())),
                    Some(Field::Null) => Ok(None),
                    other => Err(format!("{}: expected a string, found {other:?}", header[i])),
                }
            };
            let index = match fields.first() {
                Some(Field::Long(i)) if *i >= 0 => *i as u64,
                other => return Err(format!("index: expected an int64 >= 0, found {other:?}")),
            };
            let status = text(1)?.unwrap_or_default();
            let mut row = Row {
                index,
                status: Status::parse(&status).ok_or_else(|| format!("status '{status}'"))?,
                reason: text(2)?,
                time_reached: real(3)?,
                parameters: Vec::new(),
                figures: Vec::new(),
            };
            for (i, name) in header.iter().enumerate().skip(FIXED_COLUMNS.len()) {
                if table.parameters.contains(name) {
                    let v = real(i)?.ok_or_else(|| format!("{name}: null in row {index}"))?;
                    row.parameters.push((name.clone(), v));
                } else {
                    row.figures.push((name.clone(), real(i)?));
                }
            }
            table.rows.push(row);
        }
        table.sort();
        Ok(table)
    }
}
