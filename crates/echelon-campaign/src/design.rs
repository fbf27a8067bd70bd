//! Design points of a campaign.
