//! The cell file (`*.cell.toml`): the line, its geometry and the robot (TORPL.md sections 1 and 1a), loaded and validated.
