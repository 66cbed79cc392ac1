namespace crownprep::app { int case_placeholder() { return 0; } }
