// Internal to the config module: the manifest's key layout (schemas/job.schema.json) read into
// JobConfig, and the semantic checks that need several values at once (does the spout fit the
// vessel, do the particles fit the insertion lattice, ...). Units as in job_config.hpp.
#pragma once

#include "reader.hpp"
#include "spoutdem/config/job_config.hpp"

namespace spoutdem::config::detail {

/// Reads the whole manifest through root (the document object); problems go to root.issues().
JobConfig read_job(ObjectReader& root);

/// Cross-field checks on a typed config (run only when reading found no problem).
void check_scene(const JobConfig& job, Issues& issues);

}  // namespace spoutdem::config::detail
