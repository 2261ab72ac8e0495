//! Conversion of camera pixel formats (GREY, YUYV, NV12, YU12, MJPG) to the grey frame.
