#!/usr/bin/env bash
# One command from a fresh Debian 12: install, build, run the demo job, print a catalogue summary.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh spoutdem
ROOT=build/demo-root
rm -rf "$ROOT"
build/bin/spoutdem run jobs/demo.json --root "$ROOT"
echo
echo "== catalogue summary (build/bin/spoutdem query --root $ROOT '...'; SQL printf for the units) =="
build/bin/spoutdem query --root "$ROOT" \
  "SELECT job_id, COUNT(*) AS samples,
          printf('%.2f s', MIN(time_s)) AS first, printf('%.2f s', MAX(time_s)) AS last,
          printf('%.4f mm', MIN(mean_diameter_m) * 1e3) AS mean_d_min,
          printf('%.4f mm', MAX(mean_diameter_m) * 1e3) AS mean_d_max,
          MAX(particle_count) AS particles, printf('%.2f g', MAX(total_mass_kg) * 1e3) AS solids
     FROM psd_samples GROUP BY job_id"
echo
echo "== growth summary: every droplet-particle merger is a row of growth_events =="
build/bin/spoutdem query --root "$ROOT" \
  "SELECT COUNT(*) AS growth_events, COUNT(DISTINCT particle_id) AS particles_grown,
          printf('%.3f g', COALESCE(SUM(droplet_mass_kg), 0) * 1e3) AS liquid_merged,
          printf('%.2f um', AVG(diameter_after_m - diameter_before_m) * 1e6) AS growth_per_event,
          printf('%.0f %%', 100 * AVG(((x_m - 0.077) * (x_m - 0.077) + (z_m - 0.001) * (z_m - 0.001))
                                      < 0.03 * 0.03)) AS within_3cm_of_nozzle,
          printf('%.1f cm', AVG(z_m) * 100) AS mean_height
     FROM growth_events"
build/bin/spoutdem query --root "$ROOT" \
  "SELECT printf('%2d-%2d cm', CAST(z_m / 0.02 AS INTEGER) * 2, CAST(z_m / 0.02 AS INTEGER) * 2 + 2)
            AS height, COUNT(*) AS events
     FROM growth_events GROUP BY CAST(z_m / 0.02 AS INTEGER) ORDER BY CAST(z_m / 0.02 AS INTEGER)
     LIMIT 10"
echo
echo "== liquid balance (injected = merged + airborne + lost), last sample =="
build/bin/spoutdem query --root "$ROOT" \
  "SELECT printf('%.2f s', time_s) AS time, droplets_injected, droplets_merged, droplets_airborne,
          droplets_lost_outlet, droplets_lost_wall, printf('%.4f g', injected_kg * 1e3) AS injected,
          printf('%.4f g', merged_kg * 1e3) AS merged
     FROM liquid_balance ORDER BY sample_index DESC LIMIT 1"
build/bin/spoutdem status --root "$ROOT"
echo "run folder: $ROOT/runs/demo (manifest.json, checkpoints/, snapshots/particles.xdmf and gas.xdmf, log.txt)"
echo "catalogue:  $ROOT/catalog.sqlite (sqlite3 $ROOT/catalog.sqlite)"
