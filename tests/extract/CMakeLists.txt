holefill_test(extract_test SOURCES extract_test.cpp
  DEPS holefill::extract holefill::synth holefill::ops holefill::mesh holefill::shapes holefill::volume)
