holefill_test(shapes_test SOURCES shapes_test.cpp DEPS holefill::shapes holefill::mesh)
