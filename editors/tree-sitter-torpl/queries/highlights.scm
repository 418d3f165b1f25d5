; Highlights for TORPL (Neovim, Helix, Zed).

(comment) @comment
(string) @string
(cell_line file: (string) @string.special.path)
(number) @number

[
  "PROGRAM" "CELL" "END" "MACRO" "MOVE" "FROM" "TO" "VIA" "MINIMIZE"
  "PICKUP" "AT" "PLACE" "ON" "WAIT" "FOR" "TIMEOUT" "START" "PICK-AND-PLACE"
  "LOOP" "SELECT" "IN" "NEAREST" "WHERE"
] @keyword

[ "IF" "THEN" "ELSIF" "ELSE" ] @keyword.conditional
"HALT" @keyword.return
[ "AND" "OR" "NOT" "EQ" "NE" ] @keyword.operator
[ "EMPTY" "HOLDING" "TIME" "ENERGY" ] @constant.builtin
(effector_state) @constant.builtin
(state) @constant
(state (string) @constant)

[ "+" "-" "*" "=" ".." ] @operator
[ "(" ")" "[" "]" ] @punctuation.bracket
[ "," ";" ] @punctuation.delimiter

(program_header name: (_) @module)
(macro_definition name: (_) @function)
(parameters (identifier) @variable.parameter)
(call macro: (identifier) @function.call)
(for_statement variable: (identifier) @variable)
(select_statement variable: (identifier) @variable)
(part) @type
(indexed_device line: (identifier) @variable.builtin)
((identifier) @constant.builtin
  (#match? @constant.builtin "^[NF]$"))
