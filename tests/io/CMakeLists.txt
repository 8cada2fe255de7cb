holefill_test(io_ply_test SOURCES ply_test.cpp DEPS holefill::io)
holefill_test(io_ply_errors_test SOURCES ply_errors_test.cpp DEPS holefill::io)
holefill_test(io_mesh_test SOURCES mesh_io_test.cpp DEPS holefill::io)
holefill_test(io_mesh_formats_test SOURCES mesh_formats_test.cpp DEPS holefill::io holefill::mesh)
