holefill_test(extract_test SOURCES extract_test.cpp
  DEPS holefill::extract holefill::synth holefill::ops holefill::mesh holefill::shapes holefill::volume)
holefill_test(extract_estimate_test SOURCES estimate_test.cpp DEPS holefill::extract holefill::volume)
