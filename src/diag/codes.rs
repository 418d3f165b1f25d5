//! Every diagnostic code torpl can emit, declared once, with its documentation.
//!
//! The book's diagnostics index (`book/src/diagnostics.md`) is generated from this
//! table by `tests/it/book.rs`; the doc lines of each entry are its explanation there.
//! Codes are stable: a code is never reused for another meaning.
//!
//! Families (TORPL.md section 4): E00xx lexing and files, E01xx syntax, E02xx
//! limits, E08xx the cell file, E09xx the experiment file, E1xxx names and
//! types, E2xxx effector and location, E3xxx device-state safety, E4xxx
//! geometry, E5xxx dynamics, Wxxxx warnings.

use super::Severity;

impl Code {
    /// Whether the code says a file cannot be read as TORPL text at all (it
    /// does not exist, is not UTF-8, holds a NUL byte, or is too large): the
    /// command then exits with code 2, as for bad usage (TORPL.md section 3),
    /// not 1 as for a program with errors.
    pub fn unreadable_input(self) -> bool {
        matches!(self, Code::E0001 | Code::E0002 | Code::E0003 | Code::E0201)
    }
}

macro_rules! codes {
    ($( $(#[doc = $doc:literal])* $code:ident $name:literal $sev:ident $summary:literal; )*) => {
        /// A stable diagnostic code.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Code { $($code),* }

        impl Code {
            /// Every code, in declaration order.
            pub const ALL: &'static [Code] = &[$(Code::$code),*];

            /// The code as written in output, e.g. `E0101`.
            pub fn as_str(self) -> &'static str {
                match self { $(Code::$code => stringify!($code)),* }
            }

            /// A short kebab-case name, e.g. `unexpected-token`.
            pub fn name(self) -> &'static str {
                match self { $(Code::$code => $name),* }
            }

            /// The severity a diagnostic of this code has.
            pub fn severity(self) -> Severity {
                match self { $(Code::$code => Severity::$sev),* }
            }

            /// One line saying what the code means.
            pub fn summary(self) -> &'static str {
                match self { $(Code::$code => $summary),* }
            }

            /// The longer explanation (Markdown), from the doc lines above the entry.
            pub fn explanation(self) -> &'static str {
                match self { $(Code::$code => concat!($($doc, "\n"),*)),* }
            }
        }
    };
}

codes! {
    // ---- E00xx: files and lexing -------------------------------------------------

    /// The file could not be read (it does not exist, or is not readable). The
    /// command exits with code 2.
    E0001 "unreadable-file" Error "the file cannot be read";

    /// TORPL source text must be UTF-8. The diagnostic names the byte offset of
    /// the first invalid sequence; nothing else of the file is checked.
    E0002 "invalid-utf8" Error "the file is not valid UTF-8";

    /// A NUL byte (U+0000) cannot appear in a TORPL file; it usually means a
    /// binary file was passed by mistake. Like E0001, E0002 and E0201, the
    /// file cannot be read as TORPL text at all: the command exits with code 2.
    E0003 "nul-byte" Error "NUL byte in source";

    /// A character that starts no TORPL token, such as `$` or `{`.
    E0004 "invalid-character" Error "invalid character";

    /// A quoted name or string runs to the end of the line without its closing
    /// `"`. Quoted names cannot span lines.
    E0005 "unterminated-string" Error "unterminated string";

    /// An integer literal does not fit in 64 bits, or a number is malformed.
    E0006 "invalid-number" Error "invalid number literal";

    /// A file torpl was asked to write (such as `torpl run --trace F.csv`)
    /// cannot be created or written. The command exits with code 2.
    E0007 "unwritable-file" Error "an output file cannot be written";

    /// The command line is wrong: an unknown flag, a missing or malformed
    /// value (`--horizon -1`). Printed as clap's usage report, or, with
    /// `--format json`, as this diagnostic in the pseudo-file `command line`.
    /// The command exits with code 2.
    E0008 "bad-usage" Error "bad command line";

    // ---- E01xx: syntax ----------------------------------------------------------

    /// The parser found a token where the grammar allows none of that kind. The
    /// message lists what was expected. Parsing recovers at the next statement,
    /// so every syntax error of a file is reported in one run.
    E0101 "unexpected-token" Error "unexpected token";

    /// A block (`IF`, `LOOP`, `FOR`, `SELECT`, `MACRO`) is not closed by its
    /// `END` before the file ends, or is closed by the `END` of another kind of
    /// block.
    E0102 "unclosed-block" Error "block is not closed";

    /// A device state must be `FREE`, `READY`, `WORKING`, or one of the paper's
    /// quoted names `"not work-free"`, `"not work-not free"`, `"work-not free"`.
    E0103 "unknown-state" Error "unknown device state";

    /// `PROGRAM`, `CELL` and `END PROGRAM` may each appear once, `PROGRAM` and
    /// `CELL` before every statement, `END PROGRAM` last; and a `MACRO` is
    /// defined only at the top level of a program.
    E0104 "misplaced-item" Error "item out of place";

    // ---- E02xx: limits ----------------------------------------------------------

    /// torpl reads files of at most 16 MiB; a larger one is refused before it is
    /// lexed, so that no input can exhaust memory.
    E0201 "file-too-large" Error "file too large";

    /// Blocks and parentheses nest at most 200 deep. Deeper nesting is reported
    /// once, at the first token past the limit, and that part of the file is
    /// skipped, so that no input can overflow the parser's stack.
    E0202 "nesting-too-deep" Error "nesting too deep";

    /// One line holds at most 1,000 operators (`AND`, `OR`, `NOT`, `+`, `-`,
    /// `*`). A longer expression is reported and the rest of its line skipped,
    /// so that no input builds a tree too deep to walk.
    E0203 "expression-too-long" Error "expression too long";

    // ---- E08xx: the cell file ---------------------------------------------------

    /// The cell file is not valid TOML. Every syntax error is reported (at most
    /// 20), and nothing else of the file is checked. TOML nests at most 80
    /// deep.
    E0801 "cell-not-toml" Error "the cell file is not valid TOML";

    /// A key that the cell-file format does not define. The message lists the
    /// keys allowed there and suggests the nearest one; the key is then ignored,
    /// and the rest of the file is checked.
    E0802 "cell-unknown-key" Error "unknown key in the cell file";

    /// A value of the wrong type (a string where a number belongs, say), out
    /// of its range (a negative time, `nan`, a joint limit with `min > max`),
    /// or given where it does not apply (a `tooling_time` on the feeder, a
    /// `signal_latency` or `start_latency` on the feeder or the output, both
    /// `min` and `min_deg`, both `box` and `points` in one body). A value of the
    /// wrong type stops the reading of the file; every other value problem is
    /// reported in one run.
    E0803 "cell-bad-value" Error "invalid value in the cell file";

    /// A key that must be given is missing. The diagnostic points at the table
    /// that lacks it (its `[header]`), or at the file's start for the top level.
    E0804 "cell-missing-key" Error "missing key in the cell file";

    /// Two devices, positions, obstacles or parts share one name.
    E0805 "cell-duplicate-name" Error "duplicate name in the cell file";

    /// The devices of a line are, in order: one `feeder`, any number of
    /// `machine`s, one `output`.
    E0806 "cell-line-order" Error "devices out of line order";

    /// A name in the cell file (an override's `from`/`to`, the robot's
    /// `parking`) that names no device or extra position. The message suggests
    /// the nearest name, or lists them all if there are few.
    E0807 "cell-unknown-name" Error "unknown name in the cell file";

    /// The robot's joints and links do not fit together: an arm has at least two
    /// joints, and n joints have n-1 links (link i is moved by joint i+1).
    E0808 "cell-robot-shape" Error "inconsistent robot description";

    /// A cell file is at most 1 MiB, and holds at most 1,000 devices, 1,000
    /// extra positions, 1,000 obstacles, 1,000 part types, 1,000 bodies per
    /// device or obstacle, 10,000 points per convex body, 16 joints and 10,000
    /// move-time overrides. These limits keep every input within bounded time
    /// and memory; a larger file is refused, or the over-long list is reported
    /// and not checked further.
    E0809 "cell-too-large" Error "a cell-file limit is exceeded";

    /// Two `[[motion.override]]` tables give a time for the same move: the same
    /// `from` and `to`, and `holding` values that overlap (an override without
    /// `holding` covers both EMPTY and HOLDING moves). An override applies in the
    /// direction it names only, so `A` to `B` and `B` to `A` do not conflict.
    E0810 "cell-conflicting-override" Error "two overrides for one move";

    /// `torpl run` needs the line the program runs on: give `--cell`, or a
    /// `CELL "file"` line in the program. The command exits with code 2.
    E0811 "no-cell" Error "no cell file for the program";

    /// A duration's `dist` names no distribution torpl knows. The message
    /// lists them: `normal`, `uniform`, `triangular`, `lognormal`,
    /// `exponential` and `empirical`, and suggests the nearest.
    E0812 "cell-unknown-distribution" Error "unknown distribution";

    /// A distribution's parameter is out of its range or does not belong to
    /// it: a negative `sd`, a `mean` or bound that is `nan` or infinite, a
    /// negative bound or observed duration, the `mean` of a `lognormal` or
    /// an `exponential` that is not greater than 0, a `mode` given to a
    /// `normal`, or a nominal value outside the key's range (a machine's
    /// tooling time must be greater than 0).
    E0813 "cell-bad-distribution-parameter" Error "invalid distribution parameter";

    /// A distribution's bounds are out of order: `min` above `max`, a
    /// triangular `mode` outside [`min`, `max`], a normal `mean` outside its
    /// truncation bounds, or a truncation window narrower than a tenth of the
    /// normal's `sd` (almost every draw would be refused; such a window is a
    /// `uniform` distribution).
    E0814 "cell-distribution-bounds" Error "distribution bounds out of order";

    /// An `empirical` distribution whose `values` list is empty: it has
    /// nothing to sample.
    E0815 "cell-empty-empirical" Error "empirical distribution without values";

    // ---- E09xx: the experiment file (`torpl explore`) ----------------------------

    /// The experiment file is not valid TOML, or a key or value has the wrong
    /// shape: an unknown key (the message lists the keys of that table), a
    /// string where a number belongs, a missing `cell`, or none or more than
    /// one of `program`, `programs` and `synth`.
    E0901 "explore-bad-file" Error "invalid experiment file";

    /// A parameter's `key` names nothing in the base cell: a key path such as
    /// `device.A.tooling_time` or `robot.joint[2].torque_max` enters tables
    /// by key, lists of tables by an element's `name` or by a 1-based
    /// index, and must end at a number the base cell gives (a defaulted key
    /// is not in the file: write it there first; a distribution is varied
    /// through one of its parameters, `device.A.tooling_time.mean`).
    E0902 "explore-unknown-key" Error "the key names nothing in the cell";

    /// A factor's levels are wrong: an empty `values` list, a range with a
    /// `step` of 0 or of the wrong sign, `count` below 1, `log` spacing over
    /// bounds that are not both greater than 0, a layout's `steps` below 1,
    /// a value that is `nan` or infinite, or more than 100,000 levels for one
    /// factor.
    E0903 "explore-bad-levels" Error "invalid levels of a factor";

    /// A level of a factor makes the base cell invalid (a negative tooling
    /// time, a joint limit out of order): the note gives the cell's own
    /// diagnostic. Every level is checked with the other factors at the base
    /// cell's values before anything runs.
    E0904 "explore-invalid-level" Error "a level makes the cell invalid";

    /// A layout moves a body into the robot's base column (E4009) at one of
    /// its levels: the robot stands there, so no variant with that level can
    /// be built, and the layout's box or line must leave it out. Other
    /// overlaps a layout makes (a machine into a pillar) are rows of the
    /// table marked infeasible with E4008.
    E0905 "explore-layout-in-base" Error "a layout puts a body in the robot's base";

    /// The experiment has more variants than `--max-variants` (100,000 by
    /// default): the product of every factor's number of levels, or the
    /// Latin hypercube's `samples`, is too large to run. Reduce the levels,
    /// or raise the limit if you mean it.
    E0906 "explore-too-many-variants" Error "too many variants";

    /// A layout's `target` names no device, position or obstacle of the
    /// cell, or a criteria factor is given with more than one program: the
    /// moves it chooses between are the one program's.
    E0907 "explore-unknown-target" Error "unknown layout target";

    /// `torpl explore merge`: a shard's variants are missing from the files,
    /// or appear twice (the same shard given twice). The message names the
    /// shard's index (0-based, of N) and a few of its variants.
    E0908 "explore-missing-shard" Error "a shard is missing or duplicated";

    /// `torpl explore merge`: a line is not a variant of `torpl explore
    /// --format jsonl`, or the files are of different experiments (their
    /// fingerprints, the hash of the experiment, cell and program texts,
    /// differ), or of different shard counts.
    E0909 "explore-bad-shard-file" Error "not a shard of this experiment";

    // ---- E1xxx: names and types -------------------------------------------------

    /// A device name that the cell does not define.
    E1001 "unknown-device" Error "unknown device";

    /// A position name that is neither a device nor an extra position of the cell.
    E1002 "unknown-position" Error "unknown position";

    /// A part name that is not one of the cell's part types.
    E1003 "unknown-part" Error "unknown part";

    /// A call of a macro that the program does not define.
    E1004 "unknown-macro" Error "unknown macro";

    /// A macro call with a different number of arguments than the macro has
    /// parameters.
    E1005 "wrong-arity" Error "wrong number of arguments";

    /// `M[expr]` where `expr` can take a value outside `0..=F` (the feeder is
    /// `M[0]`, the output `M[F]`, with `F = N + 1`). Checked for constant
    /// expressions and expressions over `FOR` and `SELECT` variables with
    /// constant bounds, for every value the variables take.
    E1006 "index-out-of-line" Error "device index outside the line";

    /// A name in an expression that is no `FOR`, `SELECT` or macro variable and
    /// not `N` or `F`.
    E1007 "unknown-variable" Error "unknown variable";

    /// Two macros share one name. The first definition is the macro: calls
    /// expand it, and E1010 looks at its calls.
    E1008 "duplicate-macro" Error "macro defined twice";

    /// A macro lists one parameter name twice.
    E1009 "duplicate-parameter" Error "parameter listed twice";

    /// A macro calls itself, directly or through other macros. Macros are
    /// expanded in place, so a recursive macro would never finish expanding.
    E1010 "recursive-macro" Error "recursive macro";

    /// A name used where a device is needed (a condition `d EQ state`,
    /// `START d`) names a position that is not a device.
    E1011 "not-a-device" Error "not a device";

    /// An expression's value does not fit in 64 bits, for example
    /// `M[9223372036854775807 + 1]`. `torpl check` finds it in the
    /// expression itself, with or without a cell (`N` and `F` need one), for
    /// every value of the loop variables it can enumerate; `torpl run` finds
    /// the rest when the value is computed.
    E1012 "arithmetic-overflow" Error "integer overflow";

    // ---- E2xxx: effector and location -------------------------------------------
    //
    // `torpl run` reports these when the program does it, with the simulated
    // time and the state of every device.

    /// `MOVE EMPTY` or `PICKUP` while the robot holds a part: the effector
    /// must be empty.
    E2001 "effector-not-empty" Error "the robot already holds a part";

    /// `MOVE HOLDING p` or `PLACE p` while the robot does not hold a part `p`
    /// (it is empty, or holds another part type).
    E2002 "not-holding-part" Error "the robot does not hold that part";

    /// `PICKUP` or `PLACE` at a device the robot does not stand at: the robot
    /// must first `MOVE` there.
    E2003 "robot-not-there" Error "the robot is not at that position";

    /// `MOVE ... FROM p` while the robot stands somewhere else: `FROM` asserts
    /// where the move starts.
    E2004 "move-from-elsewhere" Error "the move does not start where the robot is";

    /// `PICKUP` or `PLACE` at an extra position (such as `parking`): only
    /// devices take and give parts.
    E2005 "no-device-there" Error "no device at that position";

    // ---- E3xxx: device-state safety ---------------------------------------------

    /// The paper's Failure (eq. 18): `PLACE` on a machine that is not `FREE`
    /// (it is tooling a part, or holds one). Guard the `PLACE` with
    /// `IF M[k] EQ FREE THEN`, or `WAIT FOR M[k] EQ FREE`.
    E3001 "place-on-busy-device" Error "PLACE on a device that is not FREE";

    /// The paper's Failure (eq. 18): `PICKUP` from a machine that is not
    /// `READY`: it is `FREE` (nothing to take) or still `WORKING`, or (under
    /// `start = "signal"`) it holds a part that was never started.
    E3002 "pickup-from-unready-device" Error "PICKUP from a device that is not READY";

    /// The paper's Failure (eq. 19): the feeder conveyor `M[0]` only gives parts.
    E3003 "place-on-feeder" Error "PLACE on the feeder";

    /// The paper's Failure (eq. 20): the output conveyor `M[F]` only takes parts.
    E3004 "pickup-from-output" Error "PICKUP from the output";

    /// The robot waits for a device event (a `WAIT`, a `SELECT` without `ELSE`
    /// and no candidate, or a loop pass that changed nothing) while no device
    /// is working, so nothing can ever happen again: a deadlock.
    E3005 "deadlock" Error "the robot waits for ever";

    /// The program ran a million statements at one instant of simulated time
    /// (a large `FOR` over statements that take no time, or a loop of moves
    /// that all take 0 s): torpl stops it rather than hang. The count goes on
    /// across operations of 0 s and starts again when time advances.
    E3006 "no-progress" Error "the program spends no time";

    /// `WAIT FOR c TIMEOUT t`: the condition did not hold within t seconds.
    E3007 "wait-timeout" Error "WAIT timed out";

    /// `torpl check` explored every state the program and the line can reach
    /// and none delivers a part to the output `M[F]`: the line never produces
    /// anything.
    E3008 "never-delivers" Error "the program never delivers a part";

    /// `torpl run` ended a run that went on but delivered nothing: since the
    /// last delivery (or the start), more than 100 times the line's own work
    /// on one part (every tooling, pickup and place time, at least 1 s) of
    /// simulated time passed, and more than 1000 events per device happened.
    /// Both must hold, so a robot that polls a slow machine, or a line of long
    /// tooling times, is never stopped. The diagnostic points at the statement
    /// the robot was at; `torpl check` reports E3008 for a program that no
    /// run of which delivers.
    E3009 "no-delivery" Error "the run delivers nothing";

    // ---- Wxxxx: warnings ---------------------------------------------------------

    /// A macro that no statement calls.
    W0001 "unused-macro" Warning "macro never called";

    /// An extra position of the cell (`[[position]]`) that the program never
    /// names. Devices are not reported: the line needs them all.
    W0002 "unused-position" Warning "position never used";

    /// A statement that no run can reach: it follows a `HALT`, or a `LOOP`
    /// (which only the end of the experiment ends), in the same block.
    W0003 "unreachable-statement" Warning "unreachable statement";

    /// `START d` where the statement before it is not a `PLACE` on `d`: under
    /// the paper's model the start signal accompanies the `PLACE`.
    W0004 "start-without-place" Warning "START does not follow a PLACE";

    /// A `PLACE` on a device whose cell says `start = "signal"`, where the
    /// program has no `START` of that device: the part would never be
    /// processed.
    W0005 "never-started" Warning "device never started";

    /// A `LOOP` whose body has no statement that takes time or waits (no
    /// MOVE, PICKUP, PLACE, WAIT, or SELECT without ELSE, also in the macros it
    /// calls): every pass spends no time, and the run waits for a device event
    /// between passes.
    W0006 "busy-loop" Warning "loop that never spends time";

    /// The verifier's state budget (`torpl check --max-states`, two million
    /// by default) ended the search before every reachable state was
    /// explored: what it reports holds for the states it saw, but the program
    /// is not proved safe. Where the search stops depends on the input alone.
    /// `torpl check` exits 1 unless `--allow-unproved` is given, so that a
    /// script never takes an unproved program for a proved one.
    W0010 "verification-incomplete" Warning "verification incomplete";

    /// Verification reached its wall-clock safety net (`torpl check
    /// --max-seconds`, 60 s by default) before its state budget: the program
    /// is not proved safe. Unlike W0010, where the search stops depends on
    /// the machine's speed and load; the state budget decides first on any
    /// machine unless the limit is lowered. `torpl check` exits 1 unless
    /// `--allow-unproved` is given.
    W0011 "verification-timed-out" Warning "verification stopped by its time limit";

    /// A cell-file key in radians (`min`, `max`, `step`, `rpy`, ...) holds a
    /// value of more than a full turn (2π): most likely degrees given to the
    /// radian key. Write the `_deg` key instead (`max_deg = 180`). The cell
    /// still loads.
    W0012 "more-than-a-turn" Warning "a radian value of more than a turn";
    /// A file of the plan cache (see the book's chapter on running programs)
    /// could not be used: it does not parse (truncated, or not a cache file),
    /// holds another entry than its name says, does not match its checksum, or
    /// holds a plan that does not fit the cell. torpl never trusts such a file:
    /// it plans the move afresh and writes the file again. The output is what
    /// it would be without the cache.
    W0020 "plan-cache-file-ignored" Warning "plan cache file ignored";

    /// The plan cache's directory cannot be created or written (reported once
    /// per command): the plans are made but not kept for the next run. Set
    /// `TORPL_CACHE_DIR` to a writable directory, or pass `--no-cache`.
    W0021 "plan-cache-unwritable" Warning "plan cache directory not writable";
    // ---- E4xxx: geometry ----------------------------------------------------------
    //
    // The path planner (`torpl plan`, and `torpl run` for every MOVE) reports
    // E4001-E4007, E4011 and E4012 at the position in the cell file; see the book's
    // planning chapter. E4008-E4010 are the scene's own problems, found when the cell
    // is loaded (src/plan/scene_check.rs). E4013-E4016 are `torpl plan`'s
    // --from-config and --to-config, reported on the command line.

    /// No configuration of the arm's joint grid puts the effector within the
    /// terminal tolerance of the position: it is too far from the base, too
    /// close to it, or outside what the joint limits allow. The message gives
    /// the distance of the nearest reachable effector position. Found when
    /// the cell is loaded for the devices' and the parking position, for
    /// every command; by `torpl check` for the extra positions the program
    /// names; else when a move goes there.
    E4001 "position-out-of-reach" Error "the position is out of the arm's reach";

    /// The configuration a move starts from (the parking configuration, or
    /// where the previous move ended) collides with a body of the scene or the
    /// robot itself; the message names the body. Every configuration at the
    /// parking position colliding is found when the cell is loaded.
    E4002 "start-in-collision" Error "the move starts in a collision";

    /// Every configuration that reaches the target position collides; the
    /// message names what is in the way: a body of another device or an
    /// obstacle if any configuration hits one, else what the nearest one
    /// hits. Move the position or the body, or make the link radius or the
    /// part smaller. Found when the cell is loaded for a device's position
    /// (EMPTY), else when a move goes there.
    E4003 "goal-in-collision" Error "every configuration at the target collides";

    /// A* found no collision-free path: every configuration reachable from the
    /// start was expanded (the target is walled in), or the node budget
    /// (3,000,000 expanded configurations) ran out first. The verdict depends
    /// on the input alone. The message gives the nodes expanded.
    E4004 "no-path" Error "no collision-free path";

    /// The planner takes arms of at most 8 joints whose joint grid (the product
    /// of the joints' step counts) can be indexed in 128 bits.
    E4005 "arm-too-large-to-plan" Error "the arm is too large for the path planner";

    /// The path search ran into the planner's wall-clock limit (300 s) before
    /// its node budget. The limit is only a safety net for inputs whose every
    /// node is slow to expand (a scene of very many bodies): unlike E4004,
    /// this verdict depends on the machine's speed and load. Simplify the
    /// scene, or make the joint steps coarser.
    E4006 "planning-time-limit" Error "the path search ran out of time";

    /// A move between two distinct positions whose planned path is a single
    /// configuration: the start configuration already puts the effector
    /// within the terminal tolerance ε of the target, so the joint grid
    /// cannot tell the two positions apart (its steps are too coarse for
    /// positions this close), and the move would take no time. Make the
    /// joint steps smaller, or move the positions apart.
    E4007 "positions-indistinguishable" Error "the joint grid cannot tell the positions apart";

    /// Two bodies of the work scene occupy the same space: a body of a device
    /// penetrates a body of another device or of an obstacle, deeper than
    /// 1 µm (bodies that only touch are allowed). Reported when the cell is
    /// loaded, by every command, at the later device's body (its `at`, else
    /// its `[[device.body]]` table), with a label on the other body. A
    /// device's own bodies may overlap each other, and so may two obstacles'.
    /// Move one of the bodies, or the device.
    E4008 "bodies-overlap" Error "two bodies of the scene overlap";

    /// A body of a device or an obstacle stands in the robot's base column:
    /// the cylinder of the link radius about the z axis from the floor up to
    /// the base joint at `base_height`, deeper than 1 µm. Reported when the
    /// cell is loaded, by every command, at the body, with a label on
    /// `base_height`.
    E4009 "body-in-robot-base" Error "a body stands in the robot's base column";

    /// A body of a device or an obstacle reaches below the floor, the plane
    /// z = 0 of the base frame E0, by more than 1 µm. Reported when the cell
    /// is loaded, by every command, at the body; the message gives how far
    /// below. A body standing on the floor has its lowest point at z = 0.
    E4010 "body-below-floor" Error "a body reaches below the floor";

    /// The position is within the arm's reach, but no configuration of the
    /// joint grid puts the effector within the goal tolerance of it
    /// (`motion.goal_tolerance`, by default what a grid of 1-degree steps
    /// allows): the grid is too coarse for it. The message gives the
    /// nearest grid configuration's distance, the help the tolerance that
    /// would do. A move never ends farther from its position than the
    /// tolerance, whatever the joint steps. Found when the cell is loaded
    /// for the devices' and the parking position, by `torpl check` for the
    /// positions the program names, else when a move goes there.
    E4011 "goal-tolerance-too-fine" Error "no grid configuration reaches the position within the goal tolerance";

    /// A* found no path that keeps `robot.clearance` from every body of the
    /// scene, and the same search without the clearance finds one: the move
    /// must pass somewhere narrower than the links (or the held part) plus
    /// twice the clearance. The note gives the path found without it. Make
    /// the clearance smaller, or widen the passage. Where no path exists
    /// even without the clearance, the verdict is E4004.
    E4012 "clearance-blocks-path" Error "no path keeps the clearance";

    /// `torpl plan --from-config` or `--to-config` is not one angle in
    /// degrees per joint, separated by commas (`--from-config -90,30,-60` for
    /// a 3-joint arm): an item is not a finite number, or there are more or
    /// fewer items than the arm has joints. Points at the item on the
    /// command line.
    E4013 "config-not-angles" Error "a joint configuration is not one angle per joint";

    /// An angle of `torpl plan --from-config` or `--to-config` lies outside
    /// its joint's limits (`min` to `max` of the `[[robot.joint]]`). The
    /// message gives the limits in degrees.
    E4014 "config-outside-limits" Error "a joint angle outside its limits";

    /// An angle of `torpl plan --from-config` or `--to-config` is not on the
    /// joint's grid (`min` plus a whole number of steps, within 1e-6 of a
    /// step): the planner moves between grid configurations only, and a
    /// plan starts and ends exactly where it is asked to. The help gives
    /// the nearest grid configuration.
    E4015 "config-off-grid" Error "a joint configuration off the joint grid";

    /// The configuration of `torpl plan --from-config` or `--to-config`
    /// collides, tested as the move tests every configuration (the edge
    /// margin, the clearance and the held part included, the start and
    /// target devices' bodies left out near their positions); the message
    /// names the body.
    E4016 "config-in-collision" Error "a given joint configuration collides";

    // ---- E5xxx: dynamics ----------------------------------------------------------
    //
    // The trajectory planner (`torpl plan`, and `torpl run` for every planned
    // MOVE) reports these at the move's target position in the cell file.

    /// No torque within the joints' limits can move the arm along the planned
    /// path: somewhere on it a joint cannot even hold the arm at rest (gravity
    /// alone, with the payload while HOLDING, exceeds its torque limit), or
    /// the limits leave no acceleration that keeps to the path. The message
    /// names the joint, the point of the path (its joint angles) and the
    /// torque it would need against its limit. Raise the limit, lighten the
    /// part or the links, or move the position so that the arm is less
    /// stretched.
    E5001 "trajectory-infeasible" Error "no torque within the limits can follow the path";
}
