"""auvfmu: Python tools around the project's FMUs (Monte-Carlo campaigns: auvfmu.campaign)."""
