"""Observe stage: trace records streamed to sinks (table, CSV, JSONL) and run summaries."""
