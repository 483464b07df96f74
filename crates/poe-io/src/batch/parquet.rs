//! The two Parquet tables of `poe batch` (#21): the **summary** (one row per task) and the
//! **trajectory** table (one row per sample of every plan, "long" format), written with the
//! `parquet` crate's column writers. Every column is Zstd-compressed and has statistics; strings
//! are UTF-8 (`BYTE_ARRAY` annotated `STRING`).
//!
//! # Summary table ([`summary_bytes`])
//!
//! One row per task, in the order given, in one row group (none for no tasks). File key-value
//! metadata: `poe.schema` = `"summary/1"`. The fixed columns come first:
//!
//! | column           | Parquet type                 | meaning                                    |
//! |------------------|------------------------------|--------------------------------------------|
//! | `id`             | `required binary (STRING)`   | the task's id                              |
//! | `method`         | `required binary (STRING)`   | the planner ("nr", "si-poe", "csa", "dqn") |
//! | `robot`          | `required binary (STRING)`   | the robot's name                           |
//! | `status`         | `required binary (STRING)`   | "ok", "infeasible", "timeout" or "error"   |
//! | `message`        | `optional binary (STRING)`   | why the task failed; null when ok          |
//! | `compute_time_s` | `required double`            | time spent on the task (s)                 |
//!
//! Then one `optional` column per metric, named by flattening the metrics object: a nested
//! object's keys are joined to their parent's with a dot (`smoothing.peak_jerk`,
//! `retiming.limits.velocity`; the dot is part of the column's name, not a nested group); an
//! empty object adds no column. The columns are in the order in which their names first appear
//! over the rows (row by row, each row in its own key order). A metric whose flattened name is
//! a fixed column's (`method`, `robot` and `compute_time_s` are in every plan's metrics) is
//! renamed `metrics.<name>`, so that nothing is shadowed or lost. A column's type comes from
//! its first non-null value:
//!
//! | JSON value                                           | Parquet type                                |
//! |------------------------------------------------------|---------------------------------------------|
//! | number (integers too)                                | `optional double`                           |
//! | `true` / `false`                                     | `optional boolean`                          |
//! | string                                               | `optional binary (STRING)`                  |
//! | array of numbers (nulls allowed)                     | `optional` LIST of `optional double`, below |
//! | anything else: arrays of strings, objects, or mixed  | `optional binary (STRING)`, the JSON text   |
//!
//! where the LIST is the standard three-level one,
//! `optional group <name> (LIST) { repeated group list { optional double element; } }`
//! (max definition level 3, max repetition level 1); a null inside an array is a null element.
//! A metric whose non-null values have different types in different rows (a number in one, a
//! string in another, …) is a JSON-text column: every non-null value is stored as its compact
//! JSON text (`1.5`, `"abc"` with its quotes, `[1,2]`). A row without the metric, or where it
//! is JSON `null`, holds null. A metric that is null in every row (e.g. `min_clearance_m`
//! without obstacles) is an `optional double` of nulls, unless it is an object in some row
//! (`retiming` is `null` with fixed timing): then only its dotted columns exist.
//!
//! The metric columns differ between methods — SI-PoE, CSA and DQN-IK add their own — and the
//! rows of the other methods hold null there; failed tasks have no metrics, so every metric
//! column is null in their rows. Two metrics of one row may not flatten to the same name (a key
//! `"a.b"` next to an object `"a": {"b": …}`): that is an error.
//!
//! # Trajectory table ([`trajectory_bytes`], [`consolidate`])
//!
//! One row per sample k of a plan (N rows for N samples, in order), in one row group per task.
//! Every column is `required`:
//!
//! | column                                     | Parquet type      | meaning                                 |
//! |--------------------------------------------|-------------------|-----------------------------------------|
//! | `task_id`                                  | `binary (STRING)` | the task's id                           |
//! | `sample`                                   | `int32`           | k = 0, 1, …, N − 1                      |
//! | `t`                                        | `double`          | t_k (s)                                 |
//! | `q`, `qd`, `qdd`                           | LIST (below)      | θ, θ̇, θ̈ at t_k: n entries, rad or m, /s, /s² |
//! | `tau`                                      | LIST              | RNEA torques τ_k, n entries (N·m or N)  |
//! | `tool_x`, `tool_y`, `tool_z`               | `double`          | tool position reached p(θ_k) in {s} (m) |
//! | `tool_qw`, `tool_qx`, `tool_qy`, `tool_qz` | `double`          | its orientation, unit quaternion        |
//! | `desired_x`, `desired_y`, `desired_z`      | `double`          | desired tool position in {s} (m)        |
//!
//! where the LIST is `required group <name> (LIST) { repeated group list { required double
//! element; } }` (max definition level 1, max repetition level 1), the joints in chain order.
//! The quaternions are continuous along the trajectory (q and −q are the same rotation): the
//! first sample's has qw ≥ 0, and each later one the sign that makes it closest to the one
//! before (q_k · q_{k−1} ≥ 0), so a learner sees no jumps of sign.
//!
//! Because the joint values are lists, one schema fits every robot: tasks of robots with
//! different joint counts share a table. File key-value metadata of a task's file:
//! `poe.schema` = `"trajectory/1"`, `poe.joint_names` = the plan's joint names as a JSON array
//! (one per list entry), `poe.method` = the planner. The consolidated table holds the row
//! groups of the tasks' files in the order given, copied byte for byte, and only `poe.schema` =
//! `"trajectory/1"`: joint names and methods differ between tasks (they are in each task's
//! file; the method is in the summary).

use parquet::basic::{Compression, LogicalType, PageType, Repetition, Type as PhysicalType, ZstdLevel};
use parquet::column::writer::{ColumnCloseResult, ColumnWriter};
use parquet::data_type::ByteArray;
use parquet::errors::ParquetError;
use parquet::file::metadata::{KeyValue, PageIndexPolicy, ParquetMetaData, ParquetMetaDataReader};
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{ChunkReader, FileReader};
use parquet::file::serialized_reader::SerializedFileReader;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::{Type, TypePtr};
use poe_ik::plan::Plan;
use serde_json::{Map, Value};
use std::collections::HashMap;
use std::fs::File;
use std::sync::Arc;

/// The file key-value metadata key naming a table's schema and version.
pub const SCHEMA_KEY: &str = "poe.schema";
/// `poe.schema` of the summary table.
pub const SUMMARY_SCHEMA: &str = "summary/1";
/// `poe.schema` of the trajectory table (a task's part and the consolidated table).
pub const TRAJECTORY_SCHEMA: &str = "trajectory/1";

/// Why a table could not be written or read; the message says what and where.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct TableError(pub String);

impl From<ParquetError> for TableError {
    fn from(e: ParquetError) -> Self {
        TableError(format!("parquet: {e}"))
    }
}

/// One row of the summary table: a task and how it ended.
#[derive(Clone, Debug, PartialEq)]
pub struct SummaryRow {
    /// The task's id.
    pub id: String,
    /// The planner ("nr", "si-poe", "csa", "dqn").
    pub method: String,
    /// The robot's name.
    pub robot: String,
    /// "ok", "infeasible", "timeout" or "error".
    pub status: String,
    /// Why the task failed; `None` when ok.
    pub message: Option<String>,
    /// Time spent on the task, in seconds.
    pub compute_time_s: f64,
    /// The plan's metrics (`Metrics::to_json()`); empty when the task failed.
    pub metrics: Map<String, Value>,
}

/// The summary table: one row per task, in the order given (schema in the module docs).
///
/// # Errors
/// Two metrics of one row flattening to the same column name, or the Parquet writer failing.
pub fn summary_bytes(rows: &[SummaryRow]) -> Result<Vec<u8>, TableError> {
    let columns = metric_columns(rows)?;
    let mut fields = vec![
        text_field("id", Repetition::REQUIRED)?,
        text_field("method", Repetition::REQUIRED)?,
        text_field("robot", Repetition::REQUIRED)?,
        text_field("status", Repetition::REQUIRED)?,
        text_field("message", Repetition::OPTIONAL)?,
        primitive_field("compute_time_s", PhysicalType::DOUBLE, Repetition::REQUIRED)?,
    ];
    let text = |f: fn(&SummaryRow) -> &str| Values::Text(rows.iter().map(|r| ByteArray::from(f(r))).collect());
    let mut leaves = vec![
        Leaf::required(text(|r| r.id.as_str())),
        Leaf::required(text(|r| r.method.as_str())),
        Leaf::required(text(|r| r.robot.as_str())),
        Leaf::required(text(|r| r.status.as_str())),
        optional_leaf(rows.iter().map(|r| r.message.as_deref().map(ByteArray::from)), Values::Text),
        Leaf::required(Values::Double(rows.iter().map(|r| r.compute_time_s).collect())),
    ];
    for column in &columns {
        let (field, leaf) = metric_column(column)?;
        fields.push(field);
        leaves.push(leaf);
    }
    let schema = root("poe_summary", fields)?;
    write_table(schema, vec![KeyValue::new(SCHEMA_KEY.into(), SUMMARY_SCHEMA.to_string())], leaves, rows.len())
}

/// One task's trajectory in long format (one row per sample), one row group (schema in the
/// module docs).
///
/// # Errors
/// A plan whose parts disagree in length (θ, θ̇, θ̈, τ, poses, joint names), more than
/// `i32::MAX` samples, or the Parquet writer failing.
pub fn trajectory_bytes(task_id: &str, plan: &Plan) -> Result<Vec<u8>, TableError> {
    let traj = &plan.trajectory;
    let (samples, n) = (traj.len(), traj.dof);
    let values = samples.checked_mul(n).ok_or_else(|| TableError("trajectory: N·n overflows".into()))?;
    let parts = [
        ("q", traj.q.len(), values),
        ("qd", traj.qd.len(), values),
        ("qdd", traj.qdd.len(), values),
        ("tau", plan.tau.len(), values),
        ("desired poses", plan.desired.len(), samples),
        ("achieved poses", plan.achieved.len(), samples),
        ("joint names", plan.joint_names.len(), n),
    ];
    for (what, len, expected) in parts {
        if len != expected {
            let shape = format!("{samples} samples × {n} joints");
            let message =
                format!("trajectory of task {task_id:?}: {what} has {len} values, expected {expected} ({shape})");
            return Err(TableError(message));
        }
    }
    let last = i32::try_from(samples)
        .map_err(|_| TableError(format!("trajectory of task {task_id:?}: {samples} samples, at most {}", i32::MAX)))?;
    let double = |f: &dyn Fn(usize) -> f64| Leaf::required(Values::Double((0..samples).map(f).collect()));
    let mut quaternions: Vec<[f64; 4]> = plan.achieved.iter().map(|p| unit_quaternion(&p.rotation)).collect();
    for k in 1..quaternions.len() {
        let (prev, q) = (quaternions[k - 1], &mut quaternions[k]);
        if prev.iter().zip(q.iter()).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
            q.iter_mut().for_each(|x| *x = -*x);
        }
    }
    let id = ByteArray::from(task_id);
    let leaves = vec![
        Leaf::required(Values::Text(vec![id; samples])),
        Leaf::required(Values::Int32((0..last).collect())),
        Leaf::required(Values::Double(traj.t.clone())),
        required_list_leaf(&traj.q, samples, n),
        required_list_leaf(&traj.qd, samples, n),
        required_list_leaf(&traj.qdd, samples, n),
        required_list_leaf(&plan.tau, samples, n),
        double(&|k| plan.achieved[k].translation.x),
        double(&|k| plan.achieved[k].translation.y),
        double(&|k| plan.achieved[k].translation.z),
        double(&|k| quaternions[k][0]),
        double(&|k| quaternions[k][1]),
        double(&|k| quaternions[k][2]),
        double(&|k| quaternions[k][3]),
        double(&|k| plan.desired[k].translation.x),
        double(&|k| plan.desired[k].translation.y),
        double(&|k| plan.desired[k].translation.z),
    ];
    let names = serde_json::to_string(&plan.joint_names)
        .map_err(|e| TableError(format!("trajectory of task {task_id:?}: joint names: {e}")))?;
    let key_values = vec![
        KeyValue::new(SCHEMA_KEY.into(), TRAJECTORY_SCHEMA.to_string()),
        KeyValue::new("poe.joint_names".into(), names),
        KeyValue::new("poe.method".into(), plan.method.clone()),
    ];
    write_table(trajectory_schema()?, key_values, leaves, samples)
}

/// The consolidated trajectory table: the row groups of `parts` (each a file made by
/// [`trajectory_bytes`]), in the order given, copied into one file — the column chunks (with
/// their statistics and page indexes) are copied as they are, not decoded and re-encoded — so
/// the same parts give the same bytes. Its key-value metadata is only `poe.schema`.
///
/// # Errors
/// A part that is not a readable trajectory table (another schema or `poe.schema`), or the
/// Parquet writer failing; the message names the part by its index.
pub fn consolidate(parts: &[Vec<u8>]) -> Result<Vec<u8>, TableError> {
    guarded(|| consolidate_parts(parts))
}

/// [`consolidate`], outside the panic guard.
fn consolidate_parts(parts: &[Vec<u8>]) -> Result<Vec<u8>, TableError> {
    let schema = trajectory_schema()?;
    let key_values = vec![KeyValue::new(SCHEMA_KEY.into(), TRAJECTORY_SCHEMA.to_string())];
    let mut writer = SerializedFileWriter::new(Vec::new(), schema.clone(), Arc::new(properties(key_values)))?;
    for (i, part) in parts.iter().enumerate() {
        let at = |e: ParquetError| TableError(format!("trajectory part {i}: {e}"));
        let input = in_memory(part.clone());
        let metadata = ParquetMetaDataReader::new()
            .with_page_index_policy(PageIndexPolicy::Optional)
            .parse_and_finish(&input)
            .map_err(at)?;
        let file = metadata.file_metadata();
        if file.schema() != schema.as_ref() || key_value(&metadata, SCHEMA_KEY) != Some(TRAJECTORY_SCHEMA) {
            return Err(TableError(format!("trajectory part {i}: not a {TRAJECTORY_SCHEMA} table")));
        }
        check_chunks(&metadata, part.len()).map_err(|e| TableError(format!("trajectory part {i}: {e}")))?;
        for (g, group) in metadata.row_groups().iter().enumerate() {
            let rows = u64::try_from(group.num_rows())
                .map_err(|_| TableError(format!("trajectory part {i}: row group {g} has a negative row count")))?;
            let index = metadata.page_index_for_row_group(g);
            let mut out = writer.next_row_group().map_err(at)?;
            for (c, column) in group.columns().iter().enumerate() {
                let bytes_written = u64::try_from(column.compressed_size())
                    .map_err(|_| TableError(format!("trajectory part {i}: column chunk {c} has a negative size")))?;
                let close = ColumnCloseResult {
                    bytes_written,
                    rows_written: rows,
                    metadata: column.clone(),
                    bloom_filter: None,
                    column_index: index.column_index(c).cloned(),
                    offset_index: index.offset_index(c).cloned(),
                };
                out.append_column(&input, close).map_err(at)?;
            }
            out.close().map_err(at)?;
        }
    }
    Ok(writer.into_inner()?)
}

/// Reads back (for tests and for resuming a batch): the number of rows of a table, checking
/// that the bytes are a whole, readable Parquet file — the footer parses, every page of every
/// column chunk reads and decompresses, and the pages hold the values and the row groups the
/// rows that the metadata says.
///
/// # Errors
/// Truncated or corrupt bytes, or anything that is not a Parquet file.
pub fn row_count(bytes: &[u8]) -> Result<usize, TableError> {
    guarded(|| count_rows(bytes))
}

/// [`row_count`], outside the panic guard.
fn count_rows(bytes: &[u8]) -> Result<usize, TableError> {
    let reader = SerializedFileReader::new(in_memory(bytes.to_vec()))?;
    check_chunks(reader.metadata(), bytes.len())?;
    let mut rows: i64 = 0;
    for g in 0..reader.num_row_groups() {
        let group = reader.get_row_group(g)?;
        let meta = group.metadata();
        for c in 0..meta.num_columns() {
            let mut pages = group.get_column_page_reader(c)?;
            let mut values: i64 = 0;
            while let Some(page) = pages.get_next_page()? {
                if matches!(page.page_type(), PageType::DATA_PAGE | PageType::DATA_PAGE_V2) {
                    values += i64::from(page.num_values());
                }
            }
            if values != meta.column(c).num_values() {
                return Err(TableError(format!(
                    "row group {g}, column {c}: the pages hold {values} values, the metadata says {}",
                    meta.column(c).num_values()
                )));
            }
        }
        rows = rows.checked_add(meta.num_rows()).ok_or_else(|| TableError("the row count overflows".into()))?;
    }
    let declared = reader.metadata().file_metadata().num_rows();
    if rows != declared {
        return Err(TableError(format!("the row groups hold {rows} rows, the file says {declared}")));
    }
    usize::try_from(rows).map_err(|_| TableError(format!("bad row count {rows}")))
}

/// `f()`, with a panic of the `parquet` crate on damaged bytes turned into an error (a safety net:
/// [`check_chunks`] catches the damage known to make it panic).
fn guarded<T>(f: impl FnOnce() -> Result<T, TableError>) -> Result<T, TableError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or_else(|payload| {
        let text = payload.downcast_ref::<String>().map(String::as_str);
        let text = text.or_else(|| payload.downcast_ref::<&str>().copied()).unwrap_or("no message");
        Err(TableError(format!("the parquet reader panicked on damaged bytes: {text}")))
    })
}

/// Checks that every column chunk lies inside the file of `len` bytes and every row count is
/// non-negative (the `parquet` crate's page reader asserts the offsets are not negative).
fn check_chunks(metadata: &ParquetMetaData, len: usize) -> Result<(), TableError> {
    let len = u64::try_from(len).unwrap_or(u64::MAX);
    let inside = |start: i64, size: i64| {
        let (start, size) = (u64::try_from(start).ok(), u64::try_from(size).ok());
        start.zip(size).and_then(|(s, n)| s.checked_add(n)).is_some_and(|end| end <= len)
    };
    for (g, group) in metadata.row_groups().iter().enumerate() {
        if group.num_rows() < 0 {
            return Err(TableError(format!("row group {g}: negative row count {}", group.num_rows())));
        }
        for (c, chunk) in group.columns().iter().enumerate() {
            let start = chunk.dictionary_page_offset().unwrap_or_else(|| chunk.data_page_offset());
            if !inside(start, chunk.compressed_size()) || !inside(chunk.data_page_offset(), 0) {
                return Err(TableError(format!("row group {g}, column {c}: the column chunk lies outside the file")));
            }
        }
    }
    Ok(())
}

/// The value of file key-value metadata `key`, if set.
fn key_value<'a>(metadata: &'a ParquetMetaData, key: &str) -> Option<&'a str> {
    let kv = metadata.file_metadata().key_value_metadata()?;
    kv.iter().find(|e| e.key == key).and_then(|e| e.value.as_deref())
}

/// `bytes` as the in-memory buffer the `parquet` crate reads from (`bytes::Bytes`, which this
/// crate does not depend on by name: the type is the one `ChunkReader::get_bytes` returns).
fn in_memory(bytes: Vec<u8>) -> impl ChunkReader + 'static {
    fn same_type<T: From<Vec<u8>>>(_: fn(&File, u64, usize) -> parquet::errors::Result<T>, bytes: Vec<u8>) -> T {
        T::from(bytes)
    }
    same_type(<File as ChunkReader>::get_bytes, bytes)
}

/// The writer settings of both tables: Zstd on every column, default statistics.
fn properties(key_values: Vec<KeyValue>) -> WriterProperties {
    WriterProperties::builder()
        .set_compression(Compression::ZSTD(ZstdLevel::default()))
        .set_key_value_metadata(Some(key_values))
        .build()
}

/// A column's values, by physical type.
enum Values {
    Double(Vec<f64>),
    Int32(Vec<i32>),
    Bool(Vec<bool>),
    Text(Vec<ByteArray>),
}

/// One leaf column's values with its definition and repetition levels (`None`: not needed).
struct Leaf {
    values: Values,
    def: Option<Vec<i16>>,
    rep: Option<Vec<i16>>,
}

impl Leaf {
    /// A required, non-repeated column: the values alone.
    fn required(values: Values) -> Leaf {
        Leaf { values, def: None, rep: None }
    }
}

/// An optional scalar column: definition level 1 for a value, 0 for null.
fn optional_leaf<T>(items: impl Iterator<Item = Option<T>>, wrap: fn(Vec<T>) -> Values) -> Leaf {
    let (mut values, mut def) = (Vec::new(), Vec::new());
    for item in items {
        def.push(i16::from(item.is_some()));
        values.extend(item);
    }
    Leaf { values: wrap(values), def: Some(def), rep: None }
}

/// A required LIST of required doubles, `n` entries per row: def 1 per entry (0 for an empty
/// list), rep 0 at a row's first entry, 1 after.
fn required_list_leaf(values: &[f64], rows: usize, n: usize) -> Leaf {
    let per_row = n.max(1);
    let mut def = Vec::with_capacity(rows * per_row);
    let mut rep = Vec::with_capacity(rows * per_row);
    for _ in 0..rows {
        def.extend(std::iter::repeat_n(i16::from(n > 0), per_row));
        rep.push(0);
        rep.extend(std::iter::repeat_n(1, per_row - 1));
    }
    Leaf { values: Values::Double(values.to_vec()), def: Some(def), rep: Some(rep) }
}

/// Writes `leaves` (in schema order) as one row group of `rows` rows (none when 0).
fn write_table(
    schema: TypePtr,
    key_values: Vec<KeyValue>,
    leaves: Vec<Leaf>,
    rows: usize,
) -> Result<Vec<u8>, TableError> {
    let mut writer = SerializedFileWriter::new(Vec::new(), schema, Arc::new(properties(key_values)))?;
    let columns = writer.schema_descr().num_columns();
    if columns != leaves.len() {
        return Err(TableError(format!("internal: {} columns for a schema of {columns}", leaves.len())));
    }
    if rows > 0 {
        let mut group = writer.next_row_group()?;
        for leaf in &leaves {
            let Some(mut column) = group.next_column()? else {
                return Err(TableError("internal: the row group has fewer columns than the schema".into()));
            };
            let (def, rep) = (leaf.def.as_deref(), leaf.rep.as_deref());
            match (column.untyped(), &leaf.values) {
                (ColumnWriter::DoubleColumnWriter(w), Values::Double(v)) => w.write_batch(v, def, rep)?,
                (ColumnWriter::Int32ColumnWriter(w), Values::Int32(v)) => w.write_batch(v, def, rep)?,
                (ColumnWriter::BoolColumnWriter(w), Values::Bool(v)) => w.write_batch(v, def, rep)?,
                (ColumnWriter::ByteArrayColumnWriter(w), Values::Text(v)) => w.write_batch(v, def, rep)?,
                _ => return Err(TableError("internal: a column's values do not match its type".into())),
            };
            column.close()?;
        }
        group.close()?;
    }
    Ok(writer.into_inner()?)
}

/// The message type holding `fields`.
fn root(name: &str, fields: Vec<TypePtr>) -> Result<TypePtr, TableError> {
    Ok(Arc::new(Type::group_type_builder(name).with_fields(fields).build()?))
}

/// A primitive field without a logical type.
fn primitive_field(name: &str, physical: PhysicalType, repetition: Repetition) -> Result<TypePtr, TableError> {
    Ok(Arc::new(Type::primitive_type_builder(name, physical).with_repetition(repetition).build()?))
}

/// A UTF-8 string field (`binary (STRING)`).
fn text_field(name: &str, repetition: Repetition) -> Result<TypePtr, TableError> {
    let t = Type::primitive_type_builder(name, PhysicalType::BYTE_ARRAY)
        .with_repetition(repetition)
        .with_logical_type(Some(LogicalType::String))
        .build()?;
    Ok(Arc::new(t))
}

/// The standard 3-level LIST of doubles: `<repetition> group name (LIST) { repeated group list
/// { <element> double element; } }`.
fn list_field(name: &str, repetition: Repetition, element: Repetition) -> Result<TypePtr, TableError> {
    let element = primitive_field("element", PhysicalType::DOUBLE, element)?;
    let list = Type::group_type_builder("list").with_repetition(Repetition::REPEATED).with_fields(vec![element]);
    let t = Type::group_type_builder(name)
        .with_repetition(repetition)
        .with_logical_type(Some(LogicalType::List))
        .with_fields(vec![Arc::new(list.build()?)])
        .build()?;
    Ok(Arc::new(t))
}

/// The trajectory table's schema (the module docs).
fn trajectory_schema() -> Result<TypePtr, TableError> {
    let mut fields = vec![
        text_field("task_id", Repetition::REQUIRED)?,
        primitive_field("sample", PhysicalType::INT32, Repetition::REQUIRED)?,
        primitive_field("t", PhysicalType::DOUBLE, Repetition::REQUIRED)?,
    ];
    for name in ["q", "qd", "qdd", "tau"] {
        fields.push(list_field(name, Repetition::REQUIRED, Repetition::REQUIRED)?);
    }
    let scalars = ["tool_x", "tool_y", "tool_z", "tool_qw", "tool_qx", "tool_qy", "tool_qz"];
    for name in scalars.into_iter().chain(["desired_x", "desired_y", "desired_z"]) {
        fields.push(primitive_field(name, PhysicalType::DOUBLE, Repetition::REQUIRED)?);
    }
    root("poe_trajectory", fields)
}

/// [qw, qx, qy, qz] of the rotation `r`: a unit quaternion with qw ≥ 0.
fn unit_quaternion(r: &nalgebra::Matrix3<f64>) -> [f64; 4] {
    let rotation = nalgebra::Rotation3::from_matrix_unchecked(*r);
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(&rotation).into_inner();
    let q = if q.w < 0.0 { -q } else { q };
    let norm = q.norm();
    let q = if norm > 0.0 { q / norm } else { q };
    [q.w, q.i, q.j, q.k]
}

/// What a metric column holds, from its values' JSON types.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Number,
    Bool,
    Text,
    Numbers,
    Json,
}

/// The kind of a non-null JSON value (`None` for null).
fn kind_of(v: &Value) -> Option<Kind> {
    Some(match v {
        Value::Null => return None,
        Value::Number(_) => Kind::Number,
        Value::Bool(_) => Kind::Bool,
        Value::String(_) => Kind::Text,
        Value::Array(a) if a.iter().all(|x| x.is_number() || x.is_null()) => Kind::Numbers,
        _ => Kind::Json,
    })
}

/// One flattened metric over the rows: its name, kind and per-row value (`None`: null).
struct MetricColumn<'a> {
    name: String,
    kind: Option<Kind>,
    values: Vec<Option<&'a Value>>,
    last_row: usize,
}

/// The names of the summary's fixed columns.
const FIXED: [&str; 6] = ["id", "method", "robot", "status", "message", "compute_time_s"];

/// The metric columns of `rows`, in order of first appearance (the module docs).
fn metric_columns(rows: &[SummaryRow]) -> Result<Vec<MetricColumn<'_>>, TableError> {
    let mut columns: Vec<MetricColumn<'_>> = Vec::new();
    let mut by_name: HashMap<String, usize> = HashMap::new();
    for (r, row) in rows.iter().enumerate() {
        for (name, value) in flatten(&row.metrics) {
            let name = if FIXED.contains(&name.as_str()) { format!("metrics.{name}") } else { name };
            let i = match by_name.get(&name) {
                Some(&i) => i,
                None => {
                    by_name.insert(name.clone(), columns.len());
                    columns.push(MetricColumn {
                        name,
                        kind: None,
                        values: vec![None; rows.len()],
                        last_row: usize::MAX,
                    });
                    columns.len() - 1
                }
            };
            let column = &mut columns[i];
            if column.last_row == r {
                return Err(TableError(format!(
                    "summary row {r} (task {:?}): two metrics flatten to the column name {:?}",
                    row.id, column.name
                )));
            }
            column.last_row = r;
            if let Some(kind) = kind_of(value) {
                column.values[r] = Some(value);
                column.kind = match column.kind {
                    None => Some(kind),
                    Some(k) if k == kind => Some(k),
                    Some(_) => Some(Kind::Json),
                };
            }
        }
    }
    // A metric null in every row that is an object elsewhere has only its dotted columns.
    let names: Vec<String> = columns.iter().map(|c| c.name.clone()).collect();
    columns.retain(|c| {
        let prefix = format!("{}.", c.name);
        c.kind.is_some() || !names.iter().any(|n| n.starts_with(&prefix))
    });
    Ok(columns)
}

/// The (dotted name, value) pairs of `metrics`, nested objects flattened, in key order.
fn flatten(metrics: &Map<String, Value>) -> Vec<(String, &Value)> {
    let mut out = Vec::new();
    let mut stack: Vec<(Option<String>, serde_json::map::Iter<'_>)> = vec![(None, metrics.iter())];
    while let Some((prefix, entries)) = stack.last_mut() {
        let Some((key, value)) = entries.next() else {
            stack.pop();
            continue;
        };
        let name = match prefix {
            Some(p) => format!("{p}.{key}"),
            None => key.clone(),
        };
        match value {
            Value::Object(m) => stack.push((Some(name), m.iter())),
            v => out.push((name, v)),
        }
    }
    out
}

/// A metric column's field and values.
fn metric_column(column: &MetricColumn<'_>) -> Result<(TypePtr, Leaf), TableError> {
    let (name, values) = (column.name.as_str(), &column.values);
    let mismatch = || TableError(format!("internal: metric {name:?} has a value of another type"));
    Ok(match column.kind.unwrap_or(Kind::Number) {
        Kind::Number => {
            let mut items = Vec::with_capacity(values.len());
            for v in values {
                items.push(v.map(|v| v.as_f64().ok_or_else(mismatch)).transpose()?);
            }
            let field = primitive_field(name, PhysicalType::DOUBLE, Repetition::OPTIONAL)?;
            (field, optional_leaf(items.into_iter(), Values::Double))
        }
        Kind::Bool => {
            let mut items = Vec::with_capacity(values.len());
            for v in values {
                items.push(v.map(|v| v.as_bool().ok_or_else(mismatch)).transpose()?);
            }
            let field = primitive_field(name, PhysicalType::BOOLEAN, Repetition::OPTIONAL)?;
            (field, optional_leaf(items.into_iter(), Values::Bool))
        }
        Kind::Text | Kind::Json => {
            let json = column.kind == Some(Kind::Json);
            let mut items = Vec::with_capacity(values.len());
            for v in values {
                items.push(match v {
                    None => None,
                    Some(Value::String(s)) if !json => Some(ByteArray::from(s.as_str())),
                    Some(_) if !json => return Err(mismatch()),
                    Some(v) => Some(ByteArray::from(
                        serde_json::to_string(v).map_err(|e| TableError(format!("metric {name:?}: {e}")))?.into_bytes(),
                    )),
                });
            }
            (text_field(name, Repetition::OPTIONAL)?, optional_leaf(items.into_iter(), Values::Text))
        }
        Kind::Numbers => {
            // optional list (def 1: empty list), repeated list (def 2: a null element), optional
            // element (def 3: a value).
            let (mut items, mut def, mut rep) = (Vec::new(), Vec::new(), Vec::new());
            for v in values {
                match v {
                    None => {
                        def.push(0);
                        rep.push(0);
                    }
                    Some(Value::Array(a)) if a.is_empty() => {
                        def.push(1);
                        rep.push(0);
                    }
                    Some(Value::Array(a)) => {
                        for (j, x) in a.iter().enumerate() {
                            rep.push(i16::from(j > 0));
                            match x {
                                Value::Null => def.push(2),
                                x => {
                                    items.push(x.as_f64().ok_or_else(mismatch)?);
                                    def.push(3);
                                }
                            }
                        }
                    }
                    Some(_) => return Err(mismatch()),
                }
            }
            let field = list_field(name, Repetition::OPTIONAL, Repetition::OPTIONAL)?;
            (field, Leaf { values: Values::Double(items), def: Some(def), rep: Some(rep) })
        }
    })
}
