"""fsw_gust."""
