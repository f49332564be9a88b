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
echo
echo "== growth summary: every droplet-particle merger is a row of growth_events =="
build/bin/spoutdem query --root "$ROOT" \
  "SELECT COUNT(*) AS growth_events, COUNT(DISTINCT particle_id) AS particles_grown,
          COALESCE(SUM(droplet_mass_kg), 0) AS liquid_merged_kg,
          AVG(diameter_after_m - diameter_before_m) AS mean_growth_per_event_m,
          AVG(((x_m - 0.077) * (x_m - 0.077) + (z_m - 0.001) * (z_m - 0.001)) < 0.03 * 0.03)
            AS fraction_within_3cm_of_nozzle,
          AVG(z_m) AS mean_height_m
     FROM growth_events"
build/bin/spoutdem query --root "$ROOT" \
  "SELECT CAST(z_m / 0.02 AS INTEGER) * 0.02 AS z_from_m, COUNT(*) AS events
     FROM growth_events GROUP BY 1 ORDER BY 1 LIMIT 10"
echo
echo "== liquid balance (injected = merged + airborne + lost), last sample =="
build/bin/spoutdem query --root "$ROOT" \
  "SELECT time_s, droplets_injected, droplets_merged, droplets_airborne, droplets_lost_outlet,
          droplets_lost_wall, injected_kg, merged_kg
     FROM liquid_balance ORDER BY sample_index DESC LIMIT 1"
build/bin/spoutdem status --root "$ROOT"
echo "run folder: $ROOT/runs/demo (manifest.json, checkpoints/, snapshots/particles.xdmf and gas.xdmf, log.txt)"
echo "catalogue:  $ROOT/catalog.sqlite (sqlite3 $ROOT/catalog.sqlite)"
