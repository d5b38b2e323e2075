<?xml version="1.0"?>
<!-- natmo malformed-input corpus: one link and no joint -->
<robot name="single_link">
  <link name="base"/>
</robot>
