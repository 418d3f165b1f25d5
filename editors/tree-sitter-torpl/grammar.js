/**
 * @file TORPL, the task-oriented robot programming language of Jacak and
 * Rozenblit (1992): a tree-sitter grammar for editors (Neovim, Helix, Zed).
 *
 * It follows the grammar of the torpl book (TORPL.md section 2): keywords are
 * case-insensitive, names bare or quoted, `#` comments run to the end of the
 * line, and a statement ends at a newline or `;`. It is meant for
 * highlighting, folding and indentation; `torpl check` is the judge of what
 * is valid.
 */

/** A keyword in any case, shown under its upper-case name. */
function kw(word) {
  const re = word
    .split('')
    .map((c) => (/[a-z]/i.test(c) ? `[${c.toLowerCase()}${c.toUpperCase()}]` : `\\${c}`))
    .join('');
  return alias(token(prec(2, new RegExp(re))), word);
}

function commaSep1(rule) {
  return seq(rule, repeat(seq(',', rule)));
}

module.exports = grammar({
  name: 'torpl',

  extras: ($) => [/[ \t\f]/, $.comment],

  conflicts: ($) => [],

  rules: {
    source_file: ($) =>
      seq(
        optional($._terminators),
        optional(seq($._item, repeat(seq($._terminators, $._item)), optional($._terminators))),
      ),

    _item: ($) =>
      choice($.program_header, $.cell_line, $.macro_definition, $._statement, $.end_program),

    _terminators: (_) => repeat1(choice(/\r?\n/, '\r', ';')),

    comment: (_) => token(seq('#', /[^\r\n]*/)),

    program_header: ($) => seq(kw('PROGRAM'), field('name', $._name)),
    end_program: (_) => seq(kw('END'), kw('PROGRAM')),
    cell_line: ($) => seq(kw('CELL'), field('file', $.string)),

    macro_definition: ($) =>
      seq(
        kw('MACRO'),
        field('name', $._name),
        field('parameters', $.parameters),
        optional($._terminators),
        optional($.block),
        kw('END'),
        kw('MACRO'),
      ),
    parameters: ($) => seq('(', optional(commaSep1($.identifier)), ')'),

    /** The statements of a block, each ended by a newline or `;`. */
    block: ($) => repeat1(seq($._statement, $._terminators)),

    _statement: ($) =>
      choice(
        $.move_statement,
        $.pickup_statement,
        $.place_statement,
        $.wait_statement,
        $.start_statement,
        $.pick_and_place_statement,
        $.if_statement,
        $.loop_statement,
        $.for_statement,
        $.select_statement,
        $.call,
        $.halt_statement,
      ),

    move_statement: ($) =>
      seq(
        kw('MOVE'),
        choice(kw('EMPTY'), seq(kw('HOLDING'), field('part', $.part))),
        optional(seq(kw('FROM'), field('from', $._place))),
        kw('TO'),
        field('to', $._place),
        optional(seq(kw('VIA'), commaSep1($._place))),
        optional(seq(kw('MINIMIZE'), choice(kw('TIME'), kw('ENERGY')))),
      ),
    pickup_statement: ($) => seq(kw('PICKUP'), field('part', $.part), kw('AT'), field('at', $._place)),
    place_statement: ($) => seq(kw('PLACE'), field('part', $.part), kw('ON'), field('on', $._place)),
    pick_and_place_statement: ($) =>
      seq(
        kw('PICK-AND-PLACE'),
        field('part', $.part),
        kw('FROM'),
        field('from', $._place),
        kw('TO'),
        field('to', $._place),
      ),
    wait_statement: ($) =>
      seq(kw('WAIT'), kw('FOR'), field('condition', $._condition), optional(seq(kw('TIMEOUT'), $.number))),
    start_statement: ($) => seq(kw('START'), field('device', $._place)),
    halt_statement: (_) => kw('HALT'),
    call: ($) => seq(field('macro', $.identifier), '(', optional(commaSep1($._expression)), ')'),

    if_statement: ($) =>
      seq(
        kw('IF'),
        field('condition', $._condition),
        kw('THEN'),
        optional($._terminators),
        optional($.block),
        repeat($.elsif_clause),
        optional($.else_clause),
        kw('END'),
        kw('IF'),
      ),
    elsif_clause: ($) =>
      seq(kw('ELSIF'), field('condition', $._condition), kw('THEN'), optional($._terminators), optional($.block)),
    else_clause: ($) => seq(kw('ELSE'), optional($._terminators), optional($.block)),

    loop_statement: ($) => seq(kw('LOOP'), optional($._terminators), optional($.block), kw('END'), kw('LOOP')),

    for_statement: ($) =>
      seq(
        kw('FOR'),
        field('variable', $.identifier),
        '=',
        field('from', $._expression),
        kw('TO'),
        field('to', $._expression),
        optional($._terminators),
        optional($.block),
        kw('END'),
        kw('FOR'),
      ),

    select_statement: ($) =>
      seq(
        kw('SELECT'),
        field('variable', $.identifier),
        kw('IN'),
        field('from', $._expression),
        '..',
        field('to', $._expression),
        kw('NEAREST'),
        kw('WHERE'),
        field('condition', $._condition),
        optional($._terminators),
        optional($.block),
        optional($.else_clause),
        kw('END'),
        kw('SELECT'),
      ),

    _condition: ($) =>
      choice(
        $.or_condition,
        $.and_condition,
        $.not_condition,
        $.parenthesized_condition,
        $.comparison,
        alias(kw('HOLDING'), $.effector_state),
        alias(kw('EMPTY'), $.effector_state),
      ),
    or_condition: ($) => prec.left(1, seq($._condition, kw('OR'), $._condition)),
    and_condition: ($) => prec.left(2, seq($._condition, kw('AND'), $._condition)),
    not_condition: ($) => prec(3, seq(kw('NOT'), $._condition)),
    parenthesized_condition: ($) => seq('(', $._condition, ')'),
    comparison: ($) =>
      seq(field('device', $._place), choice(kw('EQ'), kw('NE')), field('state', $.state)),
    state: ($) => choice(kw('FREE'), kw('READY'), kw('WORKING'), $.string),

    _place: ($) => choice($.indexed_device, $.identifier, $.string),
    indexed_device: ($) => seq(field('line', $.identifier), '[', field('index', $._expression), ']'),
    part: ($) => $._name,

    _expression: ($) =>
      choice($.binary_expression, $.unary_expression, $.parenthesized_expression, $.number, $.identifier),
    binary_expression: ($) =>
      choice(
        prec.left(1, seq($._expression, choice('+', '-'), $._expression)),
        prec.left(2, seq($._expression, '*', $._expression)),
      ),
    unary_expression: ($) => prec(3, seq('-', $._expression)),
    parenthesized_expression: ($) => seq('(', $._expression, ')'),

    _name: ($) => choice($.identifier, $.string),
    identifier: (_) => /[A-Za-z_][A-Za-z0-9_]*/,
    string: (_) => /"[^"\r\n]*"/,
    number: (_) => /[0-9]+(\.[0-9]+)?/,
  },
});
