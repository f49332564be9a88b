spoutdem_module(worker
  SOURCES job_runner.cpp run.cpp records.cpp status.cpp branch.cpp queue.cpp contact_report.cpp
          run_folder.cpp signals.cpp slurm.cpp step_log.cpp
  DEPS spoutdem::config
  PRIVATE_DEPS spoutdem::sim spoutdem::diagnostics spoutdem::checkpoint spoutdem::output
               spoutdem::catalog nlohmann_json::nlohmann_json)
