//! The true damper velocity statistics and the sensor settings (issue 14, items 1 and 4).
