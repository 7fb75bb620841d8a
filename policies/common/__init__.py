"""Building blocks that the allocator plug-ins share (none of them is an allocator):

| module | holds |
|--------|-------|
| ``snapshot`` | a decision's arrays; :class:`SnapshotAllocator`, the ideal allocators' template |
| ``stats`` | the decision statistics (claims log, agreement with greedy) |
| ``matching`` | array-level assignment cores (greedy matching, Hungarian) |
| ``protocol`` | one robot in the distributed mode: its view, its act, its protocol |
| ``team`` | :class:`DistributedTeam`: one protocol per robot behind the allocator interface |
| ``rounds`` | the bidding-round engine (:class:`BidRounds`) of greedy, spatial queue and auction |
| ``independent`` | :class:`IndependentRobot`: each robot picks alone |
| ``messages`` | the message kinds several plug-ins send (``BID``, ``PLAN``) |
"""
