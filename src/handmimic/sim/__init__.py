"""MuJoCo simulator server and scenes for the robot hand."""
