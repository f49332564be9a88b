// The catalogue's schema (private to the catalog module). Table and column names of CONTRACT.md
// are fixed: later versions add columns or tables, never rename.
#pragma once

namespace spoutdem::catalog::detail {

/// Written to schema_info('schema_version'); a file with a larger number is refused. A file of an
/// older version is upgraded at open, in the schema transaction: kSchemaSql creates the tables it
/// lacks, an index whose columns changed is built again (kGrowthEventIndexes), and the version row
/// is raised to this one, so that an older build, which would not keep the new tables in the
/// exactly-once protocol, refuses the file from then on.
///   1: jobs, particles, growth_events (+ by_particle (job_id, particle_id), by_time), psd_samples.
///   2: + liquid_balance; growth_events_by_particle on (job_id, particle_id, time_s); planner
///      statistics in sqlite_stat1 (kPlannerStatsSql).
///   3: + psd_samples.bed_pressure_drop_Pa (kAddedColumns; NULL in rows of older files).
inline constexpr int kSchemaVersion = 3;

/// Idempotent DDL (IF NOT EXISTS), run inside one IMMEDIATE transaction at every open.
/// The run tables are WITHOUT ROWID (small rows, always looked up by (job_id, id)); every REAL of
/// them is NOT NULL, which also refuses NaN (SQLite stores a NaN as NULL), except the columns that
/// are NULL by design (psd_samples.bed_pressure_drop_Pa without gas; the catalogue refuses a NaN
/// for them itself).
inline constexpr const char* kSchemaSql = R"sql(
CREATE TABLE IF NOT EXISTS schema_info(
  key   TEXT PRIMARY KEY NOT NULL,
  value TEXT NOT NULL
) WITHOUT ROWID;

CREATE TABLE IF NOT EXISTS jobs(
  job_id          TEXT PRIMARY KEY NOT NULL,
  manifest_json   TEXT NOT NULL,
  manifest_sha256 TEXT NOT NULL,
  state           TEXT NOT NULL
                  CHECK(state IN ('queued','running','interrupted','done','failed')),
  submitted_at    TEXT NOT NULL,
  updated_at      TEXT NOT NULL,
  started_at      TEXT,
  finished_at     TEXT,
  time_s          REAL NOT NULL DEFAULT 0,
  end_time_s      REAL NOT NULL,
  step            INTEGER NOT NULL DEFAULT 0,
  worker          TEXT,
  message         TEXT
);
CREATE INDEX IF NOT EXISTS jobs_by_state ON jobs(state, submitted_at, job_id);

CREATE TABLE IF NOT EXISTS particles(
  job_id             TEXT NOT NULL REFERENCES jobs(job_id) ON DELETE CASCADE,
  particle_id        INTEGER NOT NULL,
  initial_diameter_m REAL NOT NULL,
  initial_mass_kg    REAL NOT NULL,
  PRIMARY KEY(job_id, particle_id)
) WITHOUT ROWID;

CREATE TABLE IF NOT EXISTS growth_events(
  job_id            TEXT NOT NULL REFERENCES jobs(job_id) ON DELETE CASCADE,
  event_id          INTEGER NOT NULL,
  time_s            REAL NOT NULL,
  particle_id       INTEGER NOT NULL,
  droplet_mass_kg   REAL NOT NULL,
  diameter_before_m REAL NOT NULL,
  diameter_after_m  REAL NOT NULL,
  x_m               REAL NOT NULL,
  y_m               REAL NOT NULL,
  z_m               REAL NOT NULL,
  vx_m_s            REAL NOT NULL,
  vy_m_s            REAL NOT NULL,
  vz_m_s            REAL NOT NULL,
  nozzle            INTEGER NOT NULL,
  droplet_id        INTEGER NOT NULL,
  PRIMARY KEY(job_id, event_id)
) WITHOUT ROWID;

CREATE TABLE IF NOT EXISTS psd_samples(
  job_id          TEXT NOT NULL REFERENCES jobs(job_id) ON DELETE CASCADE,
  sample_index    INTEGER NOT NULL,
  time_s          REAL NOT NULL,
  particle_count  INTEGER NOT NULL,
  mean_diameter_m REAL NOT NULL,
  sd_diameter_m   REAL NOT NULL,
  d10_m           REAL NOT NULL,
  d50_m           REAL NOT NULL,
  d90_m           REAL NOT NULL,
  total_mass_kg   REAL NOT NULL,
  -- Mean gas pressure of the bottom layer of cells (centres at z = h_z/2) minus the outlet
  -- pressure prescribed at the top face (z = L_z), at time_s, in Pa; it includes the gas column's
  -- own weight rho_g g (L_z - h_z/2), not the drop across the lower half of the bottom layer
  -- (diagnostics/bed_pressure.hpp). NULL without gas (and in rows written under schema 1 or 2).
  bed_pressure_drop_Pa REAL,
  PRIMARY KEY(job_id, sample_index)
) WITHOUT ROWID;

-- Written at the psd_samples cadence (the same sample_index), one row per nozzle; counts since the
-- start of the run. injected = merged + airborne + lost_outlet + lost_wall (counts and kg).
CREATE TABLE IF NOT EXISTS liquid_balance(
  job_id               TEXT NOT NULL REFERENCES jobs(job_id) ON DELETE CASCADE,
  sample_index         INTEGER NOT NULL,
  time_s               REAL NOT NULL,
  nozzle               INTEGER NOT NULL,
  droplets_injected    INTEGER NOT NULL,
  droplets_merged      INTEGER NOT NULL,
  droplets_airborne    INTEGER NOT NULL,
  droplets_lost_outlet INTEGER NOT NULL,
  droplets_lost_wall   INTEGER NOT NULL,
  injected_kg          REAL NOT NULL,
  merged_kg            REAL NOT NULL,
  airborne_kg          REAL NOT NULL,
  lost_outlet_kg       REAL NOT NULL,
  lost_wall_kg         REAL NOT NULL,
  PRIMARY KEY(job_id, sample_index, nozzle)
) WITHOUT ROWID;
)sql";

/// Columns that later versions added to a table of an earlier one (kSchemaSql has them for a new
/// file; CREATE TABLE IF NOT EXISTS leaves an old table as it is). At every open, inside the schema
/// transaction, a table that lacks one gets it with ALTER TABLE ... ADD COLUMN `definition`; the
/// rows it had read NULL there. Only nullable columns can be added this way.
struct AddedColumn {
  const char* table;
  const char* column;
  const char* definition;  // after the column name: type and constraints
};
inline constexpr AddedColumn kAddedColumns[] = {
    {"psd_samples", "bed_pressure_drop_Pa", "REAL"},  // version 3
};

/// The secondary indexes of growth_events, created after kSchemaSql. At every open an index of that
/// name with other columns (a file of an older build) is dropped and built again from `sql`:
/// CREATE INDEX IF NOT EXISTS alone would keep the old definition for ever.
///   by_particle: one particle's events (~400 in a 1e7-event run), and those in a time window
///     without a lookup per event of the particle (time_s in the key; schema version 1 had
///     (job_id, particle_id) only); also in time order without a sort.
///   by_time: the events of a time window.
struct IndexDef {
  const char* name;
  const char* columns;  // as pragma_index_info lists them, comma-separated
  const char* sql;
};
inline constexpr IndexDef kGrowthEventIndexes[] = {
    {"growth_events_by_particle", "job_id,particle_id,time_s",
     "CREATE INDEX IF NOT EXISTS growth_events_by_particle "
     "ON growth_events(job_id, particle_id, time_s)"},
    {"growth_events_by_time", "job_id,time_s",
     "CREATE INDEX IF NOT EXISTS growth_events_by_time ON growth_events(job_id, time_s)"},
};

/// Fixed planner statistics (sqlite_stat1 rows, "Manually Controlling Query Plans Using SQLITE_STAT
/// Tables" in SQLite's documentation), written once into a file that has none for growth_events
/// (and again after an index of it was rebuilt). The numbers: rows of the table, then the rows
/// left by an equality on each key column of the index in turn (the primary key appended).
/// Without them SQLite guesses that `job_id = ?` alone leaves 10 rows, so it answers a query of one
/// particle (`job_id = ? AND particle_id = ?`) by walking the job's whole primary key, which avoids
/// the per-row lookups of the secondary index but reads all 1e7 events of the job. These describe a
/// 1e7-event run instead: job_id is not selective, a particle has ~400 events, times are distinct.
/// A real ANALYZE (sqlite3 shell) replaces them with measured ones, which say the same at that
/// size. The catalogue's own statements are keyed lookups and do not depend on them.
inline constexpr const char* kPlannerStatsSql = R"sql(
INSERT INTO sqlite_stat1(tbl, idx, stat) VALUES
  ('growth_events', 'growth_events',             '10000000 10000000 1'),
  ('growth_events', 'growth_events_by_particle', '10000000 10000000 400 1 1'),
  ('growth_events', 'growth_events_by_time',     '10000000 10000000 1 1');
)sql";

}  // namespace spoutdem::catalog::detail
