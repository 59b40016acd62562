"""The paper's study: every section, the scheduler that runs them, the report."""
