holefill_test(volume_test SOURCES volume_test.cpp hfv_test.cpp raw_test.cpp vri_test.cpp DEPS holefill::volume)
