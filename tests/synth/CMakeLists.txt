holefill_test(synth_test SOURCES synth_test.cpp DEPS holefill::synth holefill::shapes holefill::volume)
