holefill_module(io SOURCES ply_types.cpp ply_read.cpp ply_write.cpp mesh_io.cpp mesh_formats.cpp DEPS holefill::core)
