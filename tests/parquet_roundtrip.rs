//! Round trips through `drumdrive::output::parquet`: schema, values, metadata, row groups, and
//! the temporary-file discipline (refuse, force, drop, schema mismatch).

use std::path::Path;
use std::sync::Arc;

use arrow::datatypes::{DataType, Field};
use drumdrive::output::parquet::{
    read_column_f64_opt, read_table, write_table, Column, OutputError, Table, TableWriter, SCHEMA_VERSION,
    SCHEMA_VERSION_KEY,
};

/// A NaN with a payload other than the default one, to check bits survive.
const PAYLOAD_NAN_BITS: u64 = 0x7ff8_0000_0000_0abc;

fn special_f64() -> Vec<f64> {
    vec![
        0.0,
        -0.0,
        1.5,
        f64::NAN,
        -f64::NAN,
        f64::from_bits(PAYLOAD_NAN_BITS),
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::MIN_POSITIVE / 2.0,
    ]
}

/// One column of every kind, nine rows.
fn sample_table() -> Table {
    let rows = special_f64().len();
    let mut table = Table::new();
    table.push("t_s", Column::F64(special_f64()));
    table.push(
        "peak",
        Column::OptF64((0..rows).map(|i| (i % 3 != 0).then_some(i as f64 - 4.0)).collect()),
    );
    table.push("step", Column::I64((0..rows as i64).map(|i| i - 3).collect()));
    table.push(
        "failed_at",
        Column::OptI64((0..rows as i64).map(|i| (i % 2 == 0).then_some(i * 1000)).collect()),
    );
    table.push("ok", Column::Bool((0..rows).map(|i| i % 4 == 1).collect()));
    table.push("label", Column::Utf8((0..rows).map(|i| format!("run-{i} µ")).collect()));
    table.push(
        "why",
        Column::OptUtf8((0..rows).map(|i| (i % 3 == 0).then(|| format!("rule {i}"))).collect()),
    );
    table.push(
        "tooth_load",
        Column::ListF64(
            (0..rows)
                .map(|i| (0..i % 4).map(|k| k as f64 * 0.5 - 1.0).collect())
                .collect(),
        ),
    );
    table
}

fn metadata() -> Vec<(String, String)> {
    vec![
        ("drumdrive.version".to_owned(), "0.1.0".to_owned()),
        ("scenario".to_owned(), "{\"seed\": 7}".to_owned()),
        ("empty".to_owned(), String::new()),
    ]
}

fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}

fn tiny_table(value: f64) -> Table {
    let mut table = Table::new();
    table.push("x", Column::F64(vec![value]));
    table
}

/// Whether `temp` is a temporary file of `path` of this process: `.NAME.<host>.<pid>.<n>.tmp`
/// in the same directory.
fn is_temp_of(temp: &Path, path: &Path) -> bool {
    let name = path.file_name().unwrap().to_str().unwrap();
    let temp_name = temp.file_name().unwrap().to_str().unwrap();
    let pid = format!(".{}.", std::process::id());
    temp.parent() == path.parent()
        && temp_name.starts_with(&format!(".{name}."))
        && temp_name.ends_with(".tmp")
        && temp_name.contains(&pid)
}

/// Every file in `dir`, by name, sorted.
fn dir_listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|entry| entry.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    names
}

#[test]
fn schema_names_order_types_and_nullability_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("part-0-of-1.parquet");
    write_table(&path, sample_table(), &metadata(), false).unwrap();

    let read = read_table(&path).unwrap();
    assert_eq!(
        read.column_names(),
        ["t_s", "peak", "step", "failed_at", "ok", "label", "why", "tooth_load"]
    );
    let item = Arc::new(Field::new_list_field(DataType::Float64, false));
    assert_eq!(read.schema().fields().len(), 8);
    let expected = [
        ("t_s", DataType::Float64, false),
        ("peak", DataType::Float64, true),
        ("step", DataType::Int64, false),
        ("failed_at", DataType::Int64, true),
        ("ok", DataType::Boolean, false),
        ("label", DataType::Utf8, false),
        ("why", DataType::Utf8, true),
        ("tooth_load", DataType::List(item), false),
    ];
    for (field, (name, data_type, nullable)) in read.schema().fields().iter().zip(expected) {
        assert_eq!(field.name(), name);
        assert_eq!(field.data_type(), &data_type, "type of {name}");
        assert_eq!(field.is_nullable(), nullable, "nullability of {name}");
        assert_eq!(read.data_type(name).unwrap(), &data_type);
    }
}

#[test]
fn values_round_trip_bit_exact_with_nulls_and_empty_lists() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("values.parquet");
    let table = sample_table();
    write_table(&path, table.clone(), &metadata(), false).unwrap();

    let read = read_table(&path).unwrap();
    assert_eq!(read.num_rows(), 9);
    assert_eq!(read.num_row_groups(), 1);
    for (name, column) in &table.columns {
        match column {
            Column::F64(values) => {
                assert_eq!(bits(&read.f64_column(name).unwrap()), bits(values));
                let opt = read.opt_f64_column(name).unwrap();
                assert!(opt.iter().all(Option::is_some));
            }
            Column::OptF64(values) => {
                assert_eq!(&read.opt_f64_column(name).unwrap(), values);
                assert_eq!(&read_column_f64_opt(&path, name).unwrap(), values);
            }
            Column::I64(values) => assert_eq!(&read.i64_column(name).unwrap(), values),
            Column::OptI64(values) => assert_eq!(&read.opt_i64_column(name).unwrap(), values),
            Column::Bool(values) => assert_eq!(&read.bool_column(name).unwrap(), values),
            Column::Utf8(values) => assert_eq!(&read.utf8_column(name).unwrap(), values),
            Column::OptUtf8(values) => {
                assert_eq!(&read.opt_utf8_column(name).unwrap(), values);
                assert!(values.iter().any(Option::is_none) && values.iter().any(Option::is_some));
            }
            Column::ListF64(values) => {
                let lists = read.list_f64_column(name).unwrap();
                assert_eq!(&lists, values);
                assert!(lists.iter().any(Vec::is_empty), "an empty list is kept");
            }
        }
    }
    let projected = read_column_f64_opt(&path, "t_s").unwrap();
    let projected: Vec<f64> = projected.into_iter().map(Option::unwrap).collect();
    assert_eq!(bits(&projected), bits(&special_f64()));
}

#[test]
fn metadata_lands_in_the_parquet_footer() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("meta.parquet");
    write_table(&path, sample_table(), &metadata(), false).unwrap();

    let read = read_table(&path).unwrap();
    let mut expected: std::collections::BTreeMap<String, String> = metadata().into_iter().collect();
    expected.insert(SCHEMA_VERSION_KEY.to_owned(), SCHEMA_VERSION.to_string());
    assert_eq!(read.metadata(), &expected);

    // Straight from the Parquet footer, as pyarrow or DuckDB see it.
    let file = std::fs::File::open(&path).unwrap();
    let reader = parquet::file::reader::SerializedFileReader::new(file).unwrap();
    let footer = parquet::file::reader::FileReader::metadata(&reader);
    for column in footer.row_group(0).columns() {
        assert_eq!(column.compression(), parquet::basic::Compression::SNAPPY);
    }
    let key_values = footer.file_metadata().key_value_metadata().cloned().unwrap();
    for (key, value) in metadata() {
        let found = key_values.iter().find(|kv| kv.key == key).unwrap();
        assert_eq!(found.value.as_deref(), Some(value.as_str()));
    }
}

#[test]
fn accessors_name_the_column_when_absent_or_of_another_type() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("errors.parquet");
    write_table(&path, sample_table(), &[], false).unwrap();
    let read = read_table(&path).unwrap();

    let missing = read.f64_column("nope").unwrap_err();
    assert!(matches!(missing, OutputError::MissingColumn { .. }));
    assert!(missing.to_string().contains("`nope`"), "{missing}");

    let wrong = read.i64_column("label").unwrap_err();
    assert!(matches!(wrong, OutputError::WrongType { .. }));
    assert!(wrong.to_string().contains("`label`"), "{wrong}");
    assert!(read.list_f64_column("t_s").is_err());
    assert!(read.utf8_column("ok").is_err());
    assert!(read.bool_column("step").is_err());

    let nulls = read.f64_column("peak").unwrap_err();
    assert!(matches!(nulls, OutputError::UnexpectedNull { .. }));
    assert!(nulls.to_string().contains("`peak`"), "{nulls}");

    let projected = read_column_f64_opt(&path, "nope").unwrap_err();
    assert!(projected.to_string().contains("`nope`"), "{projected}");
    assert!(read_column_f64_opt(&path, "label").is_err());
}

#[test]
fn two_writes_make_two_row_groups_read_back_concatenated() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("two.parquet");
    let mut writer = TableWriter::create(&path, &metadata(), false).unwrap();
    writer.write(sample_table()).unwrap();
    let mut second = Table::new();
    second.push("t_s", Column::F64(vec![10.0, 11.0]));
    second.push("peak", Column::OptF64(vec![None, Some(2.0)]));
    second.push("step", Column::I64(vec![100, 101]));
    second.push("failed_at", Column::OptI64(vec![Some(5), None]));
    second.push("ok", Column::Bool(vec![true, false]));
    second.push("label", Column::Utf8(vec!["a".into(), String::new()]));
    second.push("why", Column::OptUtf8(vec![None, Some("b".into())]));
    second.push("tooth_load", Column::ListF64(vec![vec![], vec![9.0; 3]]));
    writer.write(second).unwrap();
    writer.finish().unwrap();

    let read = read_table(&path).unwrap();
    assert_eq!(read.num_row_groups(), 2);
    assert_eq!(read.num_rows(), 11);
    let mut t_s = special_f64();
    t_s.extend([10.0, 11.0]);
    assert_eq!(bits(&read.f64_column("t_s").unwrap()), bits(&t_s));
    let step = read.i64_column("step").unwrap();
    assert_eq!(&step[7..], &[4, 5, 100, 101]);
    let peak = read_column_f64_opt(&path, "peak").unwrap();
    assert_eq!(&peak[8..], &[Some(4.0), None, Some(2.0)]);
    let lists = read.list_f64_column("tooth_load").unwrap();
    assert_eq!(lists.len(), 11);
    assert_eq!(&lists[9..], &[vec![], vec![9.0; 3]]);
    assert_eq!(read.utf8_column("label").unwrap()[10], "");
    assert_eq!(dir_listing(dir.path()), ["two.parquet"]);
}

#[test]
fn create_refuses_an_existing_file_without_force_and_replaces_it_with_force() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("exists.parquet");
    write_table(&path, tiny_table(1.0), &[], false).unwrap();

    let refused = TableWriter::create(&path, &[], false).err().unwrap();
    assert!(matches!(refused, OutputError::AlreadyExists { .. }));
    let message = refused.to_string();
    assert!(message.contains(&path.display().to_string()), "{message}");
    assert!(message.contains("--force"), "{message}");
    assert!(write_table(&path, tiny_table(2.0), &[], false).is_err());
    assert_eq!(read_table(&path).unwrap().f64_column("x").unwrap(), [1.0]);

    write_table(&path, tiny_table(3.0), &[], true).unwrap();
    assert_eq!(read_table(&path).unwrap().f64_column("x").unwrap(), [3.0]);
    assert_eq!(dir_listing(dir.path()), ["exists.parquet"]);
}

#[test]
fn forced_replacement_keeps_the_old_file_until_finish() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("old.parquet");
    write_table(&path, tiny_table(1.0), &[], false).unwrap();

    let mut writer = TableWriter::create(&path, &[], true).unwrap();
    writer.write(tiny_table(2.0)).unwrap();
    assert_eq!(read_table(&path).unwrap().f64_column("x").unwrap(), [1.0]);
    drop(writer);
    assert_eq!(read_table(&path).unwrap().f64_column("x").unwrap(), [1.0]);
    assert_eq!(dir_listing(dir.path()), ["old.parquet"]);
}

#[test]
fn a_writer_dropped_before_finish_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("part-0-of-1.parquet");

    let mut writer = TableWriter::create(&path, &metadata(), false).unwrap();
    let temp = writer.temp_path().to_path_buf();
    assert!(is_temp_of(&temp, &path), "{}", temp.display());
    assert!(temp.exists(), "writes go to the dot-file temp");
    writer.write(sample_table()).unwrap();
    assert!(!path.exists(), "nothing under the final name before finish");
    drop(writer);
    assert!(!path.exists());
    assert!(!temp.exists());
    assert!(dir_listing(dir.path()).is_empty());

    let unwritten = TableWriter::create(&path, &[], false).unwrap();
    drop(unwritten);
    assert!(dir_listing(dir.path()).is_empty());

    let nothing = TableWriter::create(&path, &[], false).unwrap().finish();
    assert!(matches!(nothing, Err(OutputError::NothingWritten { .. })));
    assert!(dir_listing(dir.path()).is_empty());
}

#[test]
fn a_second_batch_with_another_schema_is_an_error_naming_the_column() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mismatch.parquet");
    let mut writer = TableWriter::create(&path, &[], false).unwrap();
    let mut first = Table::new();
    first.push("a", Column::F64(vec![1.0]));
    first.push("b", Column::I64(vec![1]));
    writer.write(first.clone()).unwrap();

    let mut retyped = Table::new();
    retyped.push("a", Column::F64(vec![2.0]));
    retyped.push("b", Column::OptI64(vec![Some(2)]));
    let error = writer.write(retyped).unwrap_err();
    assert!(matches!(error, OutputError::SchemaMismatch { .. }));
    assert!(error.to_string().contains("`b`"), "{error}");

    let mut renamed = Table::new();
    renamed.push("a", Column::F64(vec![2.0]));
    renamed.push("c", Column::I64(vec![2]));
    let error = writer.write(renamed).unwrap_err();
    assert!(error.to_string().contains("`b`"), "{error}");

    let mut shorter = Table::new();
    shorter.push("a", Column::F64(vec![2.0]));
    let error = writer.write(shorter).unwrap_err();
    assert!(error.to_string().contains("`b`"), "{error}");

    // The writer stays usable after a refused batch.
    writer.write(first).unwrap();
    writer.finish().unwrap();
    let read = read_table(&path).unwrap();
    assert_eq!(read.i64_column("b").unwrap(), [1, 1]);
    assert_eq!(read.num_row_groups(), 2);
}

#[test]
fn malformed_tables_and_reserved_metadata_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.parquet");

    let empty = write_table(&path, Table::new(), &[], false).unwrap_err();
    assert!(matches!(empty, OutputError::EmptyTable { .. }));

    let mut ragged = Table::new();
    ragged.push("a", Column::F64(vec![1.0, 2.0]));
    ragged.push("b", Column::Bool(vec![true]));
    let error = write_table(&path, ragged, &[], false).unwrap_err();
    assert!(matches!(error, OutputError::LengthMismatch { .. }));
    assert!(error.to_string().contains("`b`"), "{error}");

    let mut twice = Table::new();
    twice.push("a", Column::F64(vec![1.0]));
    twice.push("a", Column::F64(vec![2.0]));
    let error = write_table(&path, twice, &[], false).unwrap_err();
    assert!(matches!(error, OutputError::DuplicateColumn { .. }));

    let reserved = [("ARROW:schema".to_owned(), "x".to_owned())];
    let error = write_table(&path, tiny_table(1.0), &reserved, false).unwrap_err();
    assert!(matches!(error, OutputError::ReservedMetadataKey { .. }));

    assert!(dir_listing(dir.path()).is_empty());
}

#[test]
fn tables_append_rows_of_the_same_schema_and_refuse_others() {
    use drumdrive::output::parquet::{Column, Table};
    let make = |x: f64, n: i64| {
        let mut t = Table::new();
        t.push("x", Column::F64(vec![x]));
        t.push("n", Column::OptI64(vec![Some(n)]));
        t.push("l", Column::ListF64(vec![vec![x, x]]));
        t
    };
    let mut a = make(1.0, 1);
    a.append(make(2.0, 2)).unwrap();
    assert_eq!(a.rows(), 2);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.parquet");
    drumdrive::output::parquet::write_table(&path, a, &[], false).unwrap();
    let t = drumdrive::output::parquet::read_table(&path).unwrap();
    assert_eq!(t.f64_column("x").unwrap(), vec![1.0, 2.0]);
    assert_eq!(t.list_f64_column("l").unwrap(), vec![vec![1.0, 1.0], vec![2.0, 2.0]]);
    let mut b = make(1.0, 1);
    let mut other = Table::new();
    other.push("x", Column::F64(vec![3.0]));
    other.push("m", Column::OptI64(vec![None]));
    other.push("l", Column::ListF64(vec![vec![]]));
    assert!(b.append(other).unwrap_err().contains("column 1"));
    assert_eq!(b.rows(), 1, "a refused append changes nothing");
}
