"""The world outside: export to MCAP / ROS 2 bags / CSV, a Gymnasium environment and MAVLink links.
Each bridge imports its optional dependency only when used."""
