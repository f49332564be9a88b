#!/usr/bin/env bash
# One command from a fresh Debian 12: install, build, run the demo job, print a catalogue summary.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
ROOT=build/demo-root
rm -rf "$ROOT"
build/bin/spoutdem run jobs/demo.json --root "$ROOT"
echo
echo "== catalogue summary (build/bin/spoutdem query --root $ROOT '...') =="
build/bin/spoutdem query --root "$ROOT" \
  "SELECT job_id, COUNT(*) AS samples, MIN(time_s) AS t_first_s, MAX(time_s) AS t_last_s,
          MIN(mean_diameter_m) AS mean_d_min_m, MAX(mean_diameter_m) AS mean_d_max_m,
          MAX(particle_count) AS particles, MAX(total_mass_kg) AS solids_kg
     FROM psd_samples GROUP BY job_id"
build/bin/spoutdem query --root "$ROOT" \
  "SELECT COUNT(*) AS growth_events, COALESCE(SUM(droplet_mass_kg), 0) AS liquid_merged_kg FROM growth_events"
build/bin/spoutdem status --root "$ROOT"
echo "run folder: $ROOT/runs/demo (manifest.json, checkpoints/, snapshots/particles.xdmf, log.txt)"
echo "catalogue:  $ROOT/catalog.sqlite (sqlite3 $ROOT/catalog.sqlite)"
