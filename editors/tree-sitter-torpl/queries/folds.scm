[
  (macro_definition)
  (if_statement)
  (loop_statement)
  (for_statement)
  (select_statement)
] @fold
