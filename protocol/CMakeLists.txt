# protocol library: see SPEC.md
