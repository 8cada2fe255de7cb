holefill_test(handles_test SOURCES handles_test.cpp
  DEPS holefill::handles holefill::extract holefill::synth holefill::mesh holefill::shapes holefill::volume)
