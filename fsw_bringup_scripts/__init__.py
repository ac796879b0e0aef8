"""fsw_bringup_scripts."""
