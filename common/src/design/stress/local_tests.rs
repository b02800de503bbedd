//! Tests of the local stress method and the sparse checks.
use super::*;
