"""heural: HeuRAL-MATE reproduced, real-time multi-robot task allocation in a warehouse."""
