holefill_test(view_test SOURCES view_test.cpp DEPS holefill::view holefill::synth)
