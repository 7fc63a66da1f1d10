// Where the project's Python scripts (scripts/plot.py, study_report.py) and
// a Python that can run them are: what `plot` and `study` call.
#pragma once

#include <string>

namespace vt::cli {

// `name` in scripts/ next to the binary in a build or install tree, or in
// the source tree this file was compiled from (VIBROTRIAX_SCRIPTS_DIR
// overrides); empty when there is none.
std::string find_script(const std::string& name);

// A file of the source tree (configs/study.toml), found the same way.
std::string find_project_file(const std::string& relative);

// The system's python3 first (where Debian's python3-matplotlib and
// python3-h5py live), then whichever python3 is first on PATH; empty when
// neither has matplotlib, h5py and numpy.
std::string find_python();

// The message for a missing script or Python, with how to get them.
std::string python_missing_message();

}  // namespace vt::cli
