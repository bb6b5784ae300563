//! Lowering of a checked model (vdm-dsl) into the symbolic IR. Owned by the language front end.
