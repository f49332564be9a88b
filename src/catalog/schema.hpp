// The catalogue's schema (private to the catalog module). Table and column names of CONTRACT.md
// are fixed: later versions add columns or tables, never rename.
#pragma once

namespace spoutdem::catalog::detail {

/// Written to schema_info('schema_version'); a file with a larger number is refused.
inline constexpr int kSchemaVersion = 1;

/// Idempotent DDL (IF NOT EXISTS), run inside one IMMEDIATE transaction at every open.
/// The run tables are WITHOUT ROWID (small rows, always looked up by (job_id, id)); every REAL of
/// them is NOT NULL, which also refuses NaN (SQLite stores a NaN as NULL).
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
CREATE INDEX IF NOT EXISTS growth_events_by_particle ON growth_events(job_id, particle_id);
CREATE INDEX IF NOT EXISTS growth_events_by_time ON growth_events(job_id, time_s);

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
  PRIMARY KEY(job_id, sample_index)
) WITHOUT ROWID;
)sql";

}  // namespace spoutdem::catalog::detail
