//! Closed-loop scenarios.
