<?xml version="1.0" encoding="UTF-8"?>
<!--
  A small ANVIL coding scheme for posebridge: one primary track "gesture"
  whose elements carry a gesture phase and the key poses of the default
  humanoid (valuetype TimestampedPose, see docs/formats/anvil-pose.md).
  examples/gestures.anvil is an annotation that uses it.
-->
<annotation-spec>
  <head>
    <valuetype-def>
      <valueset name="phaseType">
        <value-el color="green">preparation</value-el>
        <value-el color="blue">stroke</value-el>
        <value-el color="cyan">hold</value-el>
        <value-el color="red">retraction</value-el>
      </valueset>
    </valuetype-def>
  </head>
  <body>
    <track-spec name="gesture" type="primary" color-attr="phase">
      <attribute name="phase" valuetype="phaseType" />
      <attribute name="pose" valuetype="TimestampedPose" skeleton="default" />
    </track-spec>
  </body>
</annotation-spec>
