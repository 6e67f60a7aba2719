"""Pictures people would rather look at: evaluation reports and figures."""
