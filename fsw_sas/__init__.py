"""fsw_sas."""
