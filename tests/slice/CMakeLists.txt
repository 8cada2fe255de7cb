holefill_test(slice_test SOURCES slice_test.cpp DEPS holefill::slice holefill::volume holefill::render)
