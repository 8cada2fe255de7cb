holefill_module(handles SOURCES digital_topology.cpp solid_grid.cpp handles.cpp reeb_sweep.cpp mesh_loops.cpp solid_of_mesh.cpp DEPS holefill::volume holefill::mesh holefill::extract TBB::tbb)
