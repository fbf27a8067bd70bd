//! Statistics of a campaign's runs.
