"""Reports: report.md beside the paper's tables (`report`, `paper`), figures (`plots`), algorithms side by side
(`comparison`), model choices side by side (`ablation`), table helpers (`tables`)."""
