# Files: the HDF5 archive, results tables and their journal, snapshots,
# JSON, atomic writes, checksums.
vt_module(io
  DEPENDS engine
  LIBRARIES vt_hdf5 nlohmann_json::nlohmann_json
  SOURCES
    atomic_file.cpp
    checksum.cpp
    hdf5_archive.cpp
    json.cpp
    row_journal.cpp
    series_file.cpp
    snapshot_file.cpp
)
